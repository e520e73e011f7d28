// The int8 GEMM (kernels/gemm/gemm_int8.h) against the plain reference on the same quantised
// operands (exact integer sums, the same dequantisation): every kernel level this CPU has
// (AVX512_VNNI, AVX-VNNI, AVX2 vpmaddubsw, portable), edge shapes (M, N, K off the tile and
// panel sizes, K = 1..5, several K blocks), 1 and 2 threads, every epilogue, generated rows;
// the row quantisation's SIMD and plain loops byte for byte; the quantisation error against
// fp32; AVX2's 7-bit weights at the saturation bound.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/gemm/gemm.h"
#include "kernels/gemm/gemm_int8.h"
#include "kernels/gemm/gemm_int8_traits.h"
#include "kernels/gemm/gemm_portable_kernels.h"
#include "kernels/gemm/x86/gemm_x86.h"
#include "tests/support/kernel_checks.h"

using namespace exot;

namespace {

using exot_test::RestoreRuntime;
using exot_test::random_vec;

// The int8 kernel levels this CPU can run (the ones it lacks reported).
std::vector<Isa> int8_levels() {
    std::vector<Isa> v{Isa::Scalar};
    const CpuFeatures& f = cpu_features();
    if (isa_supported(Isa::Avx2)) v.push_back(Isa::Avx2);
    else MESSAGE("skipped the AVX2 int8 kernel: this CPU has no AVX2");
    if (isa_supported(Isa::AvxVnni)) v.push_back(Isa::AvxVnni);
    else MESSAGE("skipped the AVX-VNNI int8 kernel: this CPU has no AVX-VNNI");
    if (isa_supported(Isa::Avx512) && f.avx512_vnni) v.push_back(Isa::Avx512);
    else MESSAGE("skipped the AVX512_VNNI int8 kernel: this CPU has no AVX-512 VNNI");
    return v;
}

// The kernel each level must pick for weights packed at that level.
gemm_detail::Int8Kernel expected_kernel(Isa level) {
    switch (level) {
        case Isa::Avx512: return gemm_detail::gemm_int8_kernel_avx512();
        case Isa::AvxVnni: return gemm_detail::gemm_int8_kernel_avxvnni();
        case Isa::Avx2: return gemm_detail::gemm_int8_kernel_avx2();
        default: return gemm_detail::gemm_int8_kernel_portable();
    }
}

// The kernels and the reference differ only in the fp32 epilogue (fused or not) and, with
// several K blocks, in the fp32 sum of the blocks' dequantised parts.
void expect_close(const std::vector<float>& got, const std::vector<float>& ref, int64_t M, int64_t N, int64_t ld,
                  const std::string& what) {
    double max_ref = 1.0, max_diff = 0.0;
    for (int64_t m = 0; m < M; ++m)
        for (int64_t n = 0; n < N; ++n) {
            const float g = got[size_t(m * ld + n)], r = ref[size_t(m * ld + n)];
            max_ref = std::max(max_ref, double(std::fabs(r)));
            max_diff = std::isfinite(g) ? std::max(max_diff, std::fabs(double(g) - r)) : INFINITY;
        }
    const double tol = 2e-6 * max_ref;
    INFO(what << ": max diff " << max_diff << ", tolerance " << tol);
    CHECK(max_diff <= tol);
}

}  // namespace

TEST_CASE("int8 kernels: each level picks its own kernel; lower levels keep weights packed higher usable") {
    RestoreRuntime restore;
    for (Isa level : int8_levels()) {
        REQUIRE(set_isa_limit(level));
        CHECK(int8_kernel_level() == level);
        CHECK((gemm_detail::Int8Gemm::kernel(level, int8_panel_width(level)).run == expected_kernel(level).run));
    }
    // 8-bit weights never reach the saturating vpmaddubsw kernel; 16-wide panels never the zmm one.
    if (isa_supported(Isa::Avx2)) {
        REQUIRE(set_isa_limit(Isa::Avx2));
        CHECK((gemm_detail::Int8Gemm::kernel(Isa::AvxVnni, 16).run == gemm_detail::gemm_int8_kernel_portable().run));
        CHECK((gemm_detail::Int8Gemm::kernel(Isa::Scalar, 16).run == gemm_detail::gemm_int8_kernel_portable().run));
    }
    if (isa_supported(Isa::Avx512) && cpu_features().avx512_vnni) {
        REQUIRE(set_isa_limit(Isa::Avx512));
        CHECK((gemm_detail::Int8Gemm::kernel(Isa::Avx2, 16).run != gemm_detail::gemm_int8_kernel_avx512().run));
    }
}

TEST_CASE("int8_quantize_rows: SIMD (AVX2, AVX-512) and plain loops give the same bytes; zero, tie, relu and non-finite rows") {
    RestoreRuntime restore;
    const int64_t rows = 9, lds = 1003;
    for (int64_t K : {1, 3, 4, 7, 8, 9, 15, 16, 17, 31, 32, 33, 64, 100, 1000}) {
        std::vector<float> src = random_vec(size_t(rows * lds), uint32_t(K), -3.f, 3.f);
        for (int64_t k = 0; k < K; ++k) src[size_t(1 * lds + k)] = 0.f;   // row 1: all zero
        if (K > 2) src[size_t(2 * lds + K / 2)] = std::numeric_limits<float>::quiet_NaN();
        src[size_t(3 * lds + K - 1)] = -std::numeric_limits<float>::infinity();
        // row 4: range [-127.5, 127.5], so inv = 1, the zero point 128 and the halves are ties (to even)
        for (int64_t k = 0; k < K; ++k)
            src[size_t(4 * lds + k)] = k == 0 ? 127.5f : (k == 1 ? -127.5f : float(k % 9) - 4.5f);
        for (int64_t k = 0; k < K; ++k) src[size_t(5 * lds + k)] = std::fabs(src[size_t(5 * lds + k)]);   // after a relu
        const int64_t ldd = (K + 3) / 4 * 4 + 8;
        std::vector<std::vector<uint8_t>> out;
        std::vector<std::vector<float>> sc;
        std::vector<std::vector<int32_t>> zp;
        for (Isa isa : {Isa::Scalar, Isa::Avx2, Isa::Avx512}) {
            if (!isa_supported(isa)) continue;
            REQUIRE(set_isa_limit(isa));
            out.emplace_back(size_t(rows * ldd), 7);
            sc.emplace_back(size_t(rows), -1.f);
            zp.emplace_back(size_t(rows), -1);
            int8_quantize_rows(src.data(), lds, rows, K, out.back().data(), ldd, sc.back().data(), zp.back().data());
        }
        INFO("K = " << K);
        const std::vector<uint8_t>& q = out[0];
        const int64_t padded = (K + 3) / 4 * 4;
        CHECK(sc[0][1] == 0.f);
        CHECK(std::isnan(sc[0][3]));
        if (K > 2) CHECK(std::isnan(sc[0][2]));
        for (int64_t k = 0; k < padded; ++k) {
            CHECK(q[size_t(1 * ldd + k)] == 0);
            CHECK(q[size_t(3 * ldd + k)] == 0);
        }
        if (K >= 2) {
            CHECK(sc[0][4] == 1.f);
            CHECK(zp[0][4] == 128);
            for (int64_t k = 0; k < K; ++k)
                CHECK(int(q[size_t(4 * ldd + k)]) - 128 == std::min(127, int(std::nearbyint(src[size_t(4 * lds + k)]))));
        }
        CHECK(zp[0][5] == 0);   // no negative value: all 256 codes for [0, max]
        // Every finite row: within half a step of x, the padding a zero.
        for (int64_t r : {0, 5, 6, 8})
            for (int64_t k = 0; k < padded; ++k) {
                const double x = k < K ? src[size_t(r * lds + k)] : 0.0;
                const double back = double(sc[0][size_t(r)]) * (int(q[size_t(r * ldd + k)]) - zp[0][size_t(r)]);
                CHECK(std::fabs(back - x) <= 0.5 * sc[0][size_t(r)] * (1 + 1e-4));
            }
        if (out.size() < 2) MESSAGE("K = " << K << ": no SIMD level on this CPU, only the plain loop checked");
        for (size_t v = 1; v < out.size(); ++v) {
            for (int64_t r = 0; r < rows; ++r) {
                for (int64_t k = 0; k < padded; ++k) CHECK(out[0][size_t(r * ldd + k)] == out[v][size_t(r * ldd + k)]);
                CHECK((sc[0][size_t(r)] == sc[v][size_t(r)] || (std::isnan(sc[0][size_t(r)]) && std::isnan(sc[v][size_t(r)]))));
                CHECK(zp[0][size_t(r)] == zp[v][size_t(r)]);
            }
        }
    }
}

TEST_CASE("int8 gemm matches the reference on edge shapes, several K blocks, 1 and 2 threads, every level") {
    RestoreRuntime restore;
    for (Isa level : int8_levels()) {
        REQUIRE(set_isa_limit(level));
        for (int64_t K : {1, 2, 3, 4, 5, 17, 64, 65, 255, 1100}) {
            for (int64_t N : {1, 15, 16, 17, 33, 70}) {
                std::vector<float> W = random_vec(size_t(N * K), uint32_t(7 * K + N), -1.f, 1.f);
                const PackedMatrix P = pack_weights_int8(W.data(), N, K, K);
                REQUIRE(P.int8() != nullptr);
                CHECK(P.int8()->level == level);
                for (int64_t M : {1, 2, 3, 4, 5, 7, 13, 14, 15, 29}) {
                    const int64_t lda = K + 3, ldc = N + 5;
                    std::vector<float> A = random_vec(size_t(M * lda), uint32_t(M * 131 + K), -2.f, 2.f);
                    std::vector<float> R(size_t(M * ldc), 0.f);
                    gemm_int8_reference(M, A.data(), lda, *P.int8(), R.data(), ldc, GemmEpilogue{});
                    for (int threads : {1, 2}) {
                        set_num_threads(threads);
                        std::vector<float> C(size_t(M * ldc), std::numeric_limits<float>::quiet_NaN());
                        gemm_packed(M, A.data(), lda, P, C.data(), ldc);
                        expect_close(C, R, M, N, ldc,
                                     std::string(isa_name(level)) + " M " + std::to_string(M) + " N " + std::to_string(N) +
                                         " K " + std::to_string(K) + " threads " + std::to_string(threads));
                    }
                }
            }
        }
    }
}

TEST_CASE("int8 gemm: every epilogue (bias, batch norm, residual before and after the sum, relu)") {
    RestoreRuntime restore;
    const int64_t M = 37, N = 45, K = 1500;   // two K blocks
    std::vector<float> W = random_vec(size_t(N * K), 3u), A = random_vec(size_t(M * K), 4u);
    std::vector<float> bias = random_vec(size_t(N), 5u), sc = random_vec(size_t(N), 6u, 0.5f, 2.f),
                       sh = random_vec(size_t(N), 7u), res = random_vec(size_t(M * N), 8u, -20.f, 20.f);
    for (Isa level : int8_levels()) {
        REQUIRE(set_isa_limit(level));
        set_num_threads(2);
        const PackedMatrix P = pack_weights_int8(W.data(), N, K, K);
        for (int variant = 0; variant < 5; ++variant) {
            GemmEpilogue ep;
            ep.bias = bias.data();
            ep.relu = variant != 1;
            if (variant >= 2) { ep.residual = res.data(); ep.ldr = N; }
            if (variant == 3) { ep.post_scale = sc.data(); ep.post_shift = sh.data(); }
            if (variant == 4) ep.residual_after_sum = true;
            std::vector<float> C(size_t(M * N)), R(size_t(M * N));
            gemm_packed(M, A.data(), K, P, C.data(), N, ep);
            gemm_int8_reference(M, A.data(), K, *P.int8(), R.data(), N, ep);
            expect_close(C, R, M, N, N, std::string(isa_name(level)) + " variant " + std::to_string(variant));
        }
    }
}

TEST_CASE("int8 gemm_packed_rows (generated rows) equals gemm_packed on the stored rows") {
    RestoreRuntime restore;
    const int64_t M = 90, N = 40, K = 147;
    std::vector<float> W = random_vec(size_t(N * K), 11u), A = random_vec(size_t(M * K), 12u);
    for (Isa level : int8_levels()) {
        REQUIRE(set_isa_limit(level));
        set_num_threads(2);
        const PackedMatrix P = pack_weights_int8(W.data(), N, K, K);
        std::vector<float> C(size_t(M * N)), G(size_t(M * N));
        gemm_packed(M, A.data(), K, P, C.data(), N);
        const GemmRowFill fill = [&](int64_t m0, int64_t rows, float* dst, int64_t ld) {
            for (int64_t r = 0; r < rows; ++r)
                for (int64_t k = 0; k < K; ++k) dst[r * ld + k] = A[size_t((m0 + r) * K + k)];
        };
        gemm_packed_rows(M, fill, P, G.data(), N);
        CHECK(C == G);
    }
}

TEST_CASE("int8 gemm: N wider than one N block (rows quantised once and shared by the tasks), stored and generated rows") {
    RestoreRuntime restore;
    // 600 columns: more than the driver's 512-word N block at every panel width, so the grid has
    // several N blocks even on one thread, and the rows are staged once for all of them.
    const int64_t N = 600;
    for (Isa level : int8_levels()) {
        REQUIRE(set_isa_limit(level));
        for (int64_t M : {1, 13, 14, 45}) {
            for (int64_t K : {5, 147}) {
                std::vector<float> W = random_vec(size_t(N * K), uint32_t(21 + K), -1.f, 1.f),
                                   A = random_vec(size_t(M * K), uint32_t(22 + M), -2.f, 2.f),
                                   bias = random_vec(size_t(N), 23u);
                const PackedMatrix P = pack_weights_int8(W.data(), N, K, K);
                GemmEpilogue ep;
                ep.bias = bias.data();
                ep.relu = true;
                std::vector<float> R(size_t(M * N));
                gemm_int8_reference(M, A.data(), K, *P.int8(), R.data(), N, ep);
                const GemmRowFill fill = [&](int64_t m0, int64_t rows, float* dst, int64_t ld) {
                    for (int64_t r = 0; r < rows; ++r)
                        for (int64_t k = 0; k < K; ++k) dst[r * ld + k] = A[size_t((m0 + r) * K + k)];
                };
                for (int threads : {1, 2}) {
                    set_num_threads(threads);
                    const std::string what = std::string(isa_name(level)) + " M " + std::to_string(M) + " K " +
                                             std::to_string(K) + " threads " + std::to_string(threads);
                    std::vector<float> C(size_t(M * N), std::numeric_limits<float>::quiet_NaN()), G = C;
                    gemm_packed(M, A.data(), K, P, C.data(), N, ep);
                    expect_close(C, R, M, N, N, what);
                    gemm_packed_rows(M, fill, P, G.data(), N, ep);
                    CHECK_MESSAGE(C == G, what);
                }
            }
        }
    }
}

TEST_CASE("int8 gemm: quantisation error against the fp32 product, and NaN rows stay NaN") {
    RestoreRuntime restore;
    const int64_t M = 20, N = 64, K = 576;
    std::vector<float> W = random_vec(size_t(N * K), 21u), A = random_vec(size_t(M * K), 22u);
    std::vector<float> F(size_t(M * N));
    gemm_reference(M, N, K, A.data(), K, W.data(), K, true, F.data(), N);
    for (Isa level : int8_levels()) {
        REQUIRE(set_isa_limit(level));
        const PackedMatrix P = pack_weights_int8(W.data(), N, K, K);
        std::vector<float> C(size_t(M * N));
        gemm_packed(M, A.data(), K, P, C.data(), N);
        double num = 0, den = 0;
        for (size_t i = 0; i < C.size(); ++i) {
            num += (double(C[i]) - F[i]) * (double(C[i]) - F[i]);
            den += double(F[i]) * F[i];
        }
        const double rel = std::sqrt(num / den);
        INFO(isa_name(level) << ": relative L2 error " << rel);
        // 8-bit operands: about 1%; the AVX2 level's 7-bit weights somewhat more.
        CHECK(rel < (level == Isa::Avx2 ? 0.03 : 0.02));
        CHECK(rel > 1e-4);   // it is quantised at all
        std::vector<float> An = A;
        An[size_t(5 * K + 9)] = std::numeric_limits<float>::quiet_NaN();
        gemm_packed(M, An.data(), K, P, C.data(), N);
        for (int64_t n = 0; n < N; ++n) {
            CHECK(std::isnan(C[size_t(5 * N + n)]));
            CHECK(std::isfinite(C[size_t(6 * N + n)]));
        }
    }
}

TEST_CASE("int8 AVX2 kernel: 7-bit weights at the vpmaddubsw saturation bound stay exact") {
    RestoreRuntime restore;
    if (!isa_supported(Isa::Avx2)) {
        MESSAGE("skipped: this CPU has no AVX2");
        return;
    }
    REQUIRE(set_isa_limit(Isa::Avx2));
    // Every activation quantises to code 255 and every weight to +-64: each pair sum is
    // +-2 * 255 * 64 = +-32640, next to int16's limit.
    const int64_t M = 6, N = 32, K = 256;
    std::vector<float> A(size_t(M * K), 1.f), W(size_t(N * K));
    for (int64_t n = 0; n < N; ++n)
        for (int64_t k = 0; k < K; ++k) W[size_t(n * K + k)] = (n % 2 ? -1.f : 1.f) * 0.5f;
    const PackedMatrix P = pack_weights_int8(W.data(), N, K, K);
    REQUIRE(P.int8()->qmax == 64);
    std::vector<float> C(size_t(M * N));
    gemm_packed(M, A.data(), K, P, C.data(), N);
    for (int64_t m = 0; m < M; ++m)
        for (int64_t n = 0; n < N; ++n) CHECK(C[size_t(m * N + n)] == doctest::Approx((n % 2 ? -0.5 : 0.5) * K).epsilon(1e-6));
}

TEST_CASE("int8 gemm: K = 0, M = 0, convert_to_int8 and bad arguments") {
    RestoreRuntime restore;
    std::vector<float> W = random_vec(24, 31u);
    const PackedMatrix P0 = pack_weights_int8(nullptr, 8, 0, 0);
    std::vector<float> bias(8, 1.5f), C(16, -7.f);
    GemmEpilogue ep;
    ep.bias = bias.data();
    gemm_packed(2, nullptr, 0, P0, C.data(), 8, ep);
    for (float v : C) CHECK(v == 1.5f);
    const PackedMatrix P = pack_weights_int8(W.data(), 8, 3, 3);
    gemm_packed(0, nullptr, 3, P, C.data(), 8);
    CHECK_THROWS_AS(gemm_packed(2, nullptr, 3, P, C.data(), 8), std::invalid_argument);
    CHECK_THROWS_AS(gemm_packed(2, W.data(), 2, P, C.data(), 8), std::invalid_argument);
    std::vector<float> bad(24, 1.f);
    bad[5] = std::numeric_limits<float>::infinity();
    CHECK_THROWS_AS(pack_weights_int8(bad.data(), 8, 3, 3), std::invalid_argument);
    PackedMatrix m = pack_weights(W.data(), 8, 3, 3);
    convert_to_int8(m);
    REQUIRE(m.int8() != nullptr);
    CHECK(m.panel(0) == nullptr);
    DirectConvA a;
    CHECK_THROWS_AS(gemm_packed_direct_conv(a, m, C.data(), 8), std::invalid_argument);
}

// One code for a tensor (the int8 tap path's input): the range over all values, at every ISA
// limit and thread count, on sizes across the SIMD steps and the parallel chunks; the codes
// the same bytes as a plain loop; non-finite tensors a NaN scale, all-zero ones scale 0.
TEST_CASE("int8_tensor_code and int8_quantize_with: the rule of int8_quantize_rows over a whole tensor") {
    RestoreRuntime restore;
    std::vector<Isa> limits{Isa::Scalar};
    if (isa_supported(Isa::Avx2)) limits.push_back(Isa::Avx2);
    if (isa_supported(Isa::Avx512)) limits.push_back(Isa::Avx512);
    for (Isa limit : limits) {
        REQUIRE(set_isa_limit(limit));
        for (int threads : {1, 2}) {
            set_num_threads(threads);
            for (int64_t n : {int64_t(1), int64_t(15), int64_t(37), int64_t(32768), int64_t(32769), int64_t(300001)}) {
                std::vector<float> x = random_vec(size_t(n), 21u + uint32_t(n), -0.7f, 2.f);
                x[size_t(n / 2)] = 3.5f;   // the maximum in the middle of a chunk
                float lo = 0.f, hi = 0.f;
                for (float v : x) lo = std::min(lo, v), hi = std::max(hi, v);
                const Int8Code c = int8_tensor_code(x.data(), n);
                INFO(isa_name(limit) << " threads " << threads << " n " << n);
                CHECK(c.scale == (hi - lo) / 255.f);
                CHECK(c.inv == 255.f / (hi - lo));
                CHECK(c.zero == int32_t(std::nearbyint(-lo * (255.f / (hi - lo)))));
                std::vector<uint8_t> got(static_cast<size_t>(n));
                int8_quantize_with(c, x.data(), n, got.data());
                bool same = true;
                for (int64_t k = 0; k < n; ++k) {
                    const int q = int(std::nearbyint(x[size_t(k)] * c.inv)) + c.zero;
                    same &= got[size_t(k)] == uint8_t(std::min(255, std::max(0, q)));
                }
                CHECK(same);
                x[size_t(n - 1)] = std::numeric_limits<float>::infinity();
                CHECK(std::isnan(int8_tensor_code(x.data(), n).scale));
                std::fill(x.begin(), x.end(), 0.f);
                const Int8Code z = int8_tensor_code(x.data(), n);
                CHECK(z.scale == 0.f);
                CHECK(z.zero == 0);
            }
        }
    }
}

TEST_CASE("pack_int8_strided: the plain per-column rule at every level, both layouts, reused storage, non-finite columns") {
    RestoreRuntime restore;
    struct Shape {
        int64_t K, N;
    };
    for (Isa level : int8_levels()) {
        REQUIRE(set_isa_limit(level));
        PackedInt8 p(0, 0, Isa::Scalar);   // reused across shapes and layouts, as attention does
        uint32_t seed = 70;
        for (const Shape s : {Shape{32, 528}, Shape{528, 32}, Shape{20, 37}, Shape{37, 20}, Shape{1, 9}, Shape{7, 1},
                              Shape{64, 64}, Shape{64, 64}, Shape{5, 33}}) {
            for (bool rows_contiguous : {true, false}) {
                const int64_t ld = (rows_contiguous ? s.N : s.K) + 3;
                std::vector<float> b = random_vec(size_t((rows_contiguous ? s.K : s.N) * ld), seed++, -2.f, 2.f);
                const int64_t ld_k = rows_contiguous ? ld : 1, ld_n = rows_contiguous ? 1 : ld;
                auto at = [&](int64_t k, int64_t n) -> float& { return b[size_t(k * ld_k + n * ld_n)]; };
                if (s.N > 3) at(s.K - 1, 3) = std::numeric_limits<float>::quiet_NaN();
                if (s.N > 5) at(0, 5) = std::numeric_limits<float>::infinity();
                if (s.N > 6)
                    for (int64_t k = 0; k < s.K; ++k) at(k, 6) = 0.f;
                if (s.N > 7) at(s.K / 2, 7) = 2.5f;   // a tie: x * inv = 127.5 rounds to even
                pack_int8_strided(b.data(), s.K, s.N, ld_k, ld_n, p);
                INFO("level " << isa_name(level) << " K " << s.K << " N " << s.N << " rows contiguous " << rows_contiguous);
                REQUIRE(p.k == s.K);
                REQUIRE(p.n == s.N);
                CHECK(p.level == int8_kernel_level());
                const float qmax = float(p.qmax);
                int bad = 0;
                for (int64_t n = 0; n < s.N; ++n) {
                    float amax = 0.f;
                    bool finite = true;
                    for (int64_t k = 0; k < s.K; ++k) {
                        finite &= std::isfinite(at(k, n));
                        amax = std::max(amax, std::fabs(at(k, n)));
                    }
                    const float inv = finite && amax > 0.f ? qmax / amax : 0.f;
                    int32_t sum = 0;
                    for (int64_t k = 0; k < s.K; ++k) {
                        const int q = finite ? int(std::min(qmax, std::max(-qmax, std::nearbyint(at(k, n) * inv)))) : 0;
                        sum += q;
                        bad += p.q(k, n) != q;
                    }
                    for (int64_t k = s.K; k < p.k_quads * 4; ++k) bad += p.q(k, n) != 0;   // padded quads
                    if (finite) bad += p.scale[size_t(n)] != amax / qmax;
                    else bad += !std::isnan(p.scale[size_t(n)]);
                    bad += p.sum[size_t(n)] != sum;
                }
                for (int64_t n = s.N; n < p.num_panels() * p.width; ++n) {   // the last panel's columns past N
                    for (int64_t k = 0; k < p.k_quads * 4; ++k) bad += p.q(k, n) != 0;
                    bad += p.scale[size_t(n)] != 0.f || p.sum[size_t(n)] != 0;
                }
                CHECK(bad == 0);
            }
        }
    }
}

TEST_CASE("int8 gemm on rows coded by the caller (gemm_int8_packed_coded) equals gemm_packed on the fp32 rows") {
    RestoreRuntime restore;
    for (Isa level : int8_levels()) {
        REQUIRE(set_isa_limit(level));
        for (int64_t K : {3, 32, 65, 528}) {
            for (int64_t N : {17, 32, 70}) {
                std::vector<float> W = random_vec(size_t(N * K), uint32_t(3 * K + N), -1.f, 1.f);
                const PackedMatrix P = pack_weights_int8(W.data(), N, K, K);
                for (int64_t M : {1, 14, 56}) {
                    const int64_t lda = K + 1, ldc = N + 2, words = int8_coded_row_words(K);
                    REQUIRE(words >= P.int8()->k_quads);
                    std::vector<float> A = random_vec(size_t(M * lda), uint32_t(M + 17 * K), -2.f, 3.f);
                    std::vector<uint8_t> codes(size_t(M * words * 4), 0xee);
                    std::vector<float> scales(static_cast<size_t>(M), 0.f);
                    std::vector<int32_t> zeros(static_cast<size_t>(M), 0);
                    int8_quantize_rows(A.data(), lda, M, K, codes.data(), words * 4, scales.data(), zeros.data());
                    for (int threads : {1, 2}) {
                        set_num_threads(threads);
                        std::vector<float> ref(size_t(M * ldc), 0.f), got(size_t(M * ldc), 0.f);
                        GemmEpilogue ep;
                        ep.bias = W.data();
                        gemm_packed(M, A.data(), lda, P, ref.data(), ldc, ep);
                        gemm_int8_packed_coded(M, codes.data(), words, scales.data(), zeros.data(), *P.int8(), got.data(),
                                               ldc, ep, threads > 1);
                        INFO(isa_name(level) << " M " << M << " N " << N << " K " << K << " threads " << threads);
                        CHECK(got == ref);   // the same codes, the same integer sums
                    }
                }
            }
        }
    }
    const PackedMatrix P = pack_weights_int8(std::vector<float>(64, 0.5f).data(), 8, 8, 8);
    std::vector<float> C(8);
    std::vector<uint8_t> codes(64);
    float s = 1.f;
    int32_t z = 0;
    CHECK_THROWS_AS(gemm_int8_packed_coded(1, codes.data(), 1, &s, &z, *P.int8(), C.data(), 8, GemmEpilogue{}),
                    std::invalid_argument);   // 1 word < 2 quads of K = 8
    CHECK_THROWS_AS(gemm_int8_packed_coded(1, nullptr, 4, &s, &z, *P.int8(), C.data(), 8, GemmEpilogue{}),
                    std::invalid_argument);
}
