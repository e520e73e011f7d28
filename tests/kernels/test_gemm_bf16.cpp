// The bf16 GEMM (kernels/gemm/gemm_bf16.h) against a plain reference on the same bf16-rounded
// operands with the sum in double: odd shapes, several K blocks, every epilogue, generated rows,
// both kernels (AVX512_BF16 where the CPU has it, the portable one always).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "tests/support/kernel_checks.h"
#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/gemm/gemm_bf16.h"

using namespace exot;

namespace {

using exot_test::IsaGuard;
using exot_test::random_vec;

// The kernels to check: the AVX512_BF16 one where the CPU has it (reported when it does not),
// and the portable one (the ISA limit lowered to AVX2, or scalar on a CPU without AVX2).
struct KernelChoice {
    std::string name;
    Isa limit;
};
std::vector<KernelChoice> kernels_on_this_cpu() {
    std::vector<KernelChoice> v;
    if (bf16_available()) v.push_back({"avx512_bf16", Isa::Avx512});
    else MESSAGE("skipped the AVX512_BF16 kernel: this CPU (or the active ISA) has no AVX512_BF16");
    v.push_back({"portable", best_supported_isa() >= Isa::Avx2 ? Isa::Avx2 : Isa::Scalar});
    return v;
}

uint32_t bits(float x) {
    uint32_t u;
    std::memcpy(&u, &x, sizeof u);
    return u;
}

// |got - ref| within fp32 accumulation error: bounded by sqrt(K) times the reference's scale.
// (Operands left in fp32 instead of bf16 would be off by about 1e-3 of that scale.)
void expect_close(const std::vector<float>& got, const std::vector<float>& ref, int64_t M, int64_t N, int64_t ld,
                  int64_t K, const std::string& what) {
    double max_ref = 1.0, max_diff = 0.0;
    for (int64_t m = 0; m < M; ++m)
        for (int64_t n = 0; n < N; ++n) {
            const float g = got[size_t(m * ld + n)], r = ref[size_t(m * ld + n)];
            max_ref = std::max(max_ref, double(std::fabs(r)));
            max_diff = std::isfinite(g) ? std::max(max_diff, std::fabs(double(g) - r)) : INFINITY;
        }
    const double tol = 2e-6 * std::sqrt(double(std::max<int64_t>(K, 1))) * max_ref;
    INFO(what << ": max diff " << max_diff << ", tolerance " << tol);
    CHECK(max_diff <= tol);
}

std::string shape_label(const std::string& kernel, int64_t M, int64_t N, int64_t K, int threads) {
    return kernel + " M=" + std::to_string(M) + " N=" + std::to_string(N) + " K=" + std::to_string(K) +
           " threads=" + std::to_string(threads);
}

}  // namespace

TEST_CASE("bf16 rounding: to nearest even, subnormals to zero, inf and NaN kept") {
    CHECK(bf16_from_float(1.0f) == 0x3F80);
    CHECK(bf16_from_float(-2.0f) == 0xC000);
    CHECK(bf16_from_float(1.0f + 0x1p-8f) == 0x3F80);          // tie: down to the even mantissa
    CHECK(bf16_from_float(1.0f + 0x1p-7f + 0x1p-8f) == 0x3F82); // tie: up to the even mantissa
    CHECK(bf16_from_float(1.0f + 0x1p-8f + 0x1p-20f) == 0x3F81); // above the tie
    CHECK(bf16_from_float(std::numeric_limits<float>::infinity()) == 0x7F80);
    CHECK(bf16_from_float(-std::numeric_limits<float>::infinity()) == 0xFF80);
    CHECK(bf16_from_float(std::numeric_limits<float>::denorm_min()) == 0x0000);
    CHECK(bf16_from_float(-std::numeric_limits<float>::denorm_min()) == 0x8000);
    CHECK(bf16_from_float(std::numeric_limits<float>::max()) == 0x7F80);   // rounds up to inf
    CHECK(std::isnan(float_from_bf16(bf16_from_float(std::numeric_limits<float>::quiet_NaN()))));
    CHECK(std::isnan(float_from_bf16(bf16_from_float(std::numeric_limits<float>::signaling_NaN()))));
    CHECK(float_from_bf16(0x3F80) == 1.0f);
    CHECK(bf16_round(3.14159265f) == 3.140625f);
}

TEST_CASE("bf16_convert_rows equals bf16_from_float bit for bit, odd K padded with zero") {
    IsaGuard guard;
    std::vector<float> src = random_vec(7 * 101, 5, -3.f, 3.f);
    // Values that exercise the rounding rule and the special cases.
    src[0] = 1.0f + 0x1p-8f;
    src[1] = 1.0f + 0x1p-7f + 0x1p-8f;
    src[2] = std::numeric_limits<float>::denorm_min();
    src[3] = -std::numeric_limits<float>::infinity();
    src[4] = std::numeric_limits<float>::max();
    src[5] = -0.0f;
    for (const KernelChoice& kc : kernels_on_this_cpu()) {
        REQUIRE(set_isa_limit(kc.limit));
        for (int64_t K : {1, 2, 15, 16, 17, 31, 32, 33, 63, 64, 65, 100, 101}) {
            const int64_t ldd = 104;
            std::vector<uint16_t> dst(size_t(7 * ldd), 0xFFFF);
            bf16_convert_rows(src.data(), 101, 7, K, dst.data(), ldd);
            int bad = 0;
            for (int64_t r = 0; r < 7; ++r) {
                for (int64_t k = 0; k < K; ++k) bad += dst[size_t(r * ldd + k)] != bf16_from_float(src[size_t(r * 101 + k)]);
                if (K % 2) bad += dst[size_t(r * ldd + K)] != 0;
                for (int64_t k = (K + 1) / 2 * 2; k < ldd; ++k) bad += dst[size_t(r * ldd + k)] != 0xFFFF;  // untouched
            }
            INFO(kc.name << " K=" << K);
            CHECK(bad == 0);
        }
    }
}

TEST_CASE("bf16 gemm matches the reference on odd shapes, several K blocks, 1 and 2 threads") {
    IsaGuard guard;
    for (const KernelChoice& kc : kernels_on_this_cpu()) {
        REQUIRE(set_isa_limit(kc.limit));
        for (int threads : {1, 2}) {
            set_num_threads(threads);
            for (int64_t M : {1, 2, 3, 4, 13, 14, 15, 29, 200})
                for (int64_t N : {1, 5, 31, 32, 33, 70})
                    for (int64_t K : {1, 2, 3, 7, 64, 255, 513, 1030}) {
                        if (M * N * K > 4000000) continue;
                        const int64_t lda = K + 3, ldc = N + 2;
                        const std::vector<float> A = random_vec(size_t(M * lda), uint32_t(M * 7 + K));
                        const std::vector<float> W = random_vec(size_t(N * K), uint32_t(N * 13 + K));   // [N, K]
                        std::vector<float> B(size_t(K * N));   // the same matrix as [K, N] for the reference
                        for (int64_t n = 0; n < N; ++n)
                            for (int64_t k = 0; k < K; ++k) B[size_t(k * N + n)] = W[size_t(n * K + k)];
                        const PackedMatrix P = pack_weights_bf16(W.data(), N, K, K);
                        REQUIRE(P.bf16() != nullptr);
                        std::vector<float> C(size_t(M * ldc), NAN), R(size_t(M * ldc), 0.f);
                        gemm_packed(M, A.data(), lda, P, C.data(), ldc);
                        gemm_bf16_reference(M, N, K, A.data(), lda, B.data(), N, R.data(), ldc, GemmEpilogue{});
                        expect_close(C, R, M, N, ldc, K, shape_label(kc.name, M, N, K, threads));
                        // Columns past N are not written.
                        bool pad_untouched = true;
                        for (int64_t m = 0; m < M; ++m)
                            for (int64_t n = N; n < ldc; ++n) pad_untouched &= std::isnan(C[size_t(m * ldc + n)]);
                        CHECK(pad_untouched);
                    }
        }
    }
}

TEST_CASE("bf16 gemm: the reference itself rounds the operands (an fp32 product differs)") {
    // Guards the reference: if it (or the kernels) skipped the rounding, the comparison above
    // would still pass with fp32 operands.
    const int64_t M = 8, N = 8, K = 256;
    const std::vector<float> A = random_vec(size_t(M * K), 1), B = random_vec(size_t(K * N), 2);
    std::vector<float> R(size_t(M * N)), F(size_t(M * N));
    gemm_bf16_reference(M, N, K, A.data(), K, B.data(), N, R.data(), N, GemmEpilogue{});
    gemm_reference(M, N, K, A.data(), K, B.data(), N, false, F.data(), N);
    double worst = 0;
    for (size_t i = 0; i < R.size(); ++i) worst = std::max(worst, std::fabs(double(R[i]) - F[i]));
    CHECK(worst > 1e-3);
    CHECK(worst < 0.2);
}

TEST_CASE("bf16 gemm with every epilogue (bias, batch norm, residual before and after the sum, relu)") {
    IsaGuard guard;
    const int64_t M = 37, N = 45, K = 700;   // two K blocks, an edge tile and an edge panel
    const std::vector<float> A = random_vec(size_t(M * K), 3);
    const std::vector<float> W = random_vec(size_t(N * K), 4);
    std::vector<float> B(size_t(K * N));
    for (int64_t n = 0; n < N; ++n)
        for (int64_t k = 0; k < K; ++k) B[size_t(k * N + n)] = W[size_t(n * K + k)];
    const std::vector<float> bias = random_vec(size_t(N), 5, -4.f, 4.f), scale = random_vec(size_t(N), 6, 0.5f, 2.f),
                             shift = random_vec(size_t(N), 7), res = random_vec(size_t(M * N), 8, -5.f, 5.f);
    const PackedMatrix P = pack_weights_bf16(W.data(), N, K, K);
    for (const KernelChoice& kc : kernels_on_this_cpu()) {
        REQUIRE(set_isa_limit(kc.limit));
        set_num_threads(2);
        for (int combo = 0; combo < 32; ++combo) {
            GemmEpilogue ep;
            ep.bias = combo & 1 ? bias.data() : nullptr;
            if (combo & 2) {
                ep.post_scale = scale.data();
                ep.post_shift = shift.data();
            }
            ep.residual = combo & 4 ? res.data() : nullptr;
            ep.ldr = N;
            ep.relu = combo & 8;
            ep.residual_after_sum = combo & 16;
            ep.k_block = 64;   // ignored by the bf16 kernels
            std::vector<float> C(size_t(M * N)), R(size_t(M * N));
            gemm_packed(M, A.data(), K, P, C.data(), N, ep);
            gemm_bf16_reference(M, N, K, A.data(), K, B.data(), N, R.data(), N, ep);
            expect_close(C, R, M, N, N, K, kc.name + " epilogue combo " + std::to_string(combo));
        }
        // The residual may be C itself when it joins the first block's sum.
        std::vector<float> C = res, R(size_t(M * N));
        GemmEpilogue ep;
        ep.bias = bias.data();
        ep.residual = C.data();
        ep.ldr = N;
        ep.relu = true;
        gemm_packed(M, A.data(), K, P, C.data(), N, ep);
        GemmEpilogue ref_ep = ep;
        ref_ep.residual = res.data();
        gemm_bf16_reference(M, N, K, A.data(), K, B.data(), N, R.data(), N, ref_ep);
        expect_close(C, R, M, N, N, K, kc.name + " residual aliasing C");
    }
}

TEST_CASE("bf16 gemm_packed_rows (generated rows) equals gemm_packed on the stored rows") {
    IsaGuard guard;
    const int64_t M = 301, N = 64, K = 577;
    const std::vector<float> A = random_vec(size_t(M * K), 9);
    const std::vector<float> W = random_vec(size_t(N * K), 10);
    const PackedMatrix P = pack_weights_bf16(W.data(), N, K, K);
    for (const KernelChoice& kc : kernels_on_this_cpu()) {
        REQUIRE(set_isa_limit(kc.limit));
        for (int threads : {1, 2}) {
            set_num_threads(threads);
            GemmEpilogue ep;
            ep.relu = true;
            std::vector<float> C1(size_t(M * N)), C2(size_t(M * N));
            gemm_packed(M, A.data(), K, P, C1.data(), N, ep);
            const GemmRowFill fill = [&](int64_t m0, int64_t rows, float* dst, int64_t ld) {
                for (int64_t r = 0; r < rows; ++r) std::memcpy(dst + r * ld, &A[size_t((m0 + r) * K)], sizeof(float) * K);
            };
            gemm_packed_rows(M, fill, P, C2.data(), N, ep);
            INFO(kc.name << " threads=" << threads);
            CHECK(C1 == C2);
        }
    }
}

TEST_CASE("convert_to_bf16 keeps the matrix whatever panel width it was packed with") {
    IsaGuard guard;
    const int64_t M = 20, N = 50, K = 33;
    const std::vector<float> A = random_vec(size_t(M * K), 11), W = random_vec(size_t(N * K), 12);
    std::vector<float> B(size_t(K * N));
    for (int64_t n = 0; n < N; ++n)
        for (int64_t k = 0; k < K; ++k) B[size_t(k * N + n)] = W[size_t(n * K + k)];
    std::vector<float> R(size_t(M * N));
    gemm_bf16_reference(M, N, K, A.data(), K, B.data(), N, R.data(), N, GemmEpilogue{});
    std::vector<Isa> pack_isas{Isa::Scalar};
    if (best_supported_isa() >= Isa::Avx2) pack_isas.push_back(Isa::Avx2);
    if (best_supported_isa() == Isa::Avx512) pack_isas.push_back(Isa::Avx512);
    for (Isa isa : pack_isas) {
        REQUIRE(set_isa_limit(isa));
        PackedMatrix P = pack_weights_kn(B.data(), K, N, N);
        CHECK(unpack_kn(P) == B);
        convert_to_bf16(P);
        REQUIRE(P.bf16() != nullptr);
        CHECK(P.k() == K);
        CHECK(P.n() == N);
        CHECK_THROWS_AS(unpack_kn(P), std::invalid_argument);
        set_isa_limit(best_supported_isa());
        std::vector<float> C(size_t(M * N));
        gemm_packed(M, A.data(), K, P, C.data(), N);
        expect_close(C, R, M, N, N, K, std::string("packed for ") + isa_name(isa));
    }
}

TEST_CASE("bf16 gemm: K = 0, M = 0 and bad arguments") {
    const std::vector<float> W(8 * 3, 1.f);
    const PackedMatrix P = pack_weights_bf16(W.data(), 8, 3, 3);
    const PackedMatrix P0 = pack_weights_bf16(nullptr, 8, 0, 0);
    const std::vector<float> bias(8, 2.f), A(4 * 3, 1.f);
    std::vector<float> C(4 * 8, NAN);
    GemmEpilogue ep;
    ep.bias = bias.data();
    gemm_packed(4, A.data(), 3, P0, C.data(), 8, ep);
    for (float v : C) CHECK(v == 2.f);
    gemm_packed(0, nullptr, 3, P, C.data(), 8);   // nothing to do
    CHECK_THROWS_AS(gemm_packed(4, A.data(), 2, P, C.data(), 8), std::invalid_argument);  // lda < K
    CHECK_THROWS_AS(gemm_packed(4, A.data(), 3, P, C.data(), 7), std::invalid_argument);  // ldc < N
    // The residual after the sum may be C only when K is one block (here: 2 pairs), and never
    // with another row stride.
    GemmEpilogue alias;
    alias.residual = C.data();
    alias.ldr = 8;
    alias.residual_after_sum = true;
    CHECK(gemm_residual_may_be_output(P, alias, 8));
    CHECK_FALSE(gemm_residual_may_be_output(P, alias, 9));
    const std::vector<float> wide = random_vec(size_t(2000 * 8), 31);
    const PackedMatrix Pk = pack_weights_kn_bf16(wide.data(), 2000, 8, 8);
    const std::vector<float> Ak(4 * 2000, 1.f);
    CHECK_FALSE(gemm_residual_may_be_output(Pk, alias, 8));
    CHECK_THROWS_AS(gemm_packed(4, Ak.data(), 2000, Pk, C.data(), 8, alias), std::invalid_argument);
    // Ones are exact in bf16: the sum is exactly K + bias.
    gemm_packed(4, A.data(), 3, P, C.data(), 8, ep);
    for (float v : C) CHECK(bits(v) == bits(5.f));
}
