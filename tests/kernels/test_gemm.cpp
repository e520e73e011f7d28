#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/gemm/gemm.h"
#include "tests/support/kernel_checks.h"

using namespace exot;
using namespace exot_test;

namespace {

// Compares rows [0,M) x cols [0,N) of two strided matrices; the bound scales with sqrt(K) and
// the reference's magnitude, so it stays meaningful for large K yet catches a dropped term.
void expect_close(const float* got, const float* ref, int64_t M, int64_t N, int64_t ld, int64_t K,
                  const std::string& what) {
    double max_ref = 1.0, max_diff = 0.0;
    for (int64_t m = 0; m < M; ++m)
        for (int64_t n = 0; n < N; ++n) {
            max_ref = std::max(max_ref, static_cast<double>(std::fabs(ref[m * ld + n])));
            const double d = std::fabs(static_cast<double>(got[m * ld + n]) - ref[m * ld + n]);
            max_diff = std::isnan(got[m * ld + n]) ? INFINITY : std::max(max_diff, d);
        }
    const double tol = 1e-5 * std::sqrt(static_cast<double>(std::max<int64_t>(K, 1))) * max_ref;
    INFO(what);
    CHECK(max_diff <= tol);
}

std::string isa_label(Isa isa, int threads) {
    return std::string(isa_name(isa)) + " threads=" + std::to_string(threads);
}

}  // namespace

TEST_CASE("gemm matches the reference on odd shapes, both B layouts, every ISA") {
    IsaGuard guard;
    const int64_t Ms[] = {1, 2, 3, 7, 13, 15, 29, 31, 33, 65, 100};
    const int64_t Ns[] = {1, 2, 3, 15, 16, 17, 31, 33, 47, 65, 100};
    const int64_t Ks[] = {1, 2, 3, 7, 13, 31, 33, 65, 257};
    for (Isa isa : cpu_isas()) {
        REQUIRE(set_isa_limit(isa));
        for (int threads : {1, 2}) {
            set_num_threads(threads);
            for (bool trans_b : {false, true})
                for (int64_t M : Ms)
                    for (int64_t N : Ns)
                        for (int64_t K : Ks) {
                            const int64_t lda = K + 3, ldb = (trans_b ? K : N) + 5, ldc = N + 2;
                            const auto A = random_vec(static_cast<size_t>(M * lda), 1);
                            const auto B = random_vec(static_cast<size_t>((trans_b ? N : K) * ldb), 2);
                            std::vector<float> C(static_cast<size_t>(M * ldc), std::nanf(""));
                            std::vector<float> R(C.size(), 0.f);
                            gemm(M, N, K, A.data(), lda, B.data(), ldb, trans_b, C.data(), ldc);
                            gemm_reference(M, N, K, A.data(), lda, B.data(), ldb, trans_b, R.data(), ldc);
                            expect_close(C.data(), R.data(), M, N, ldc, K,
                                         isa_label(isa, threads) + " M=" + std::to_string(M) + " N=" +
                                             std::to_string(N) + " K=" + std::to_string(K) +
                                             (trans_b ? " B^T" : " B"));
                            // Padding columns of C (between N and ldc) are never written.
                            bool pad_untouched = true;
                            for (int64_t m = 0; m < M; ++m)
                                for (int64_t n = N; n < ldc; ++n)
                                    pad_untouched = pad_untouched && std::isnan(C[static_cast<size_t>(m * ldc + n)]);
                            CHECK(pad_untouched);
                        }
        }
    }
}

TEST_CASE("gemm alpha and beta, large K (several K blocks) and large M, N") {
    IsaGuard guard;
    struct Case { int64_t M, N, K; float alpha, beta; };
    const Case cases[] = {{7, 33, 65, 0.5f, 0.f},  {13, 31, 600, 1.f, 1.f},  {100, 65, 257, -1.5f, 0.25f},
                          {257, 257, 31, 2.f, -1.f}, {3, 100, 1000, 1.f, 0.5f}, {65, 2, 513, 0.f, 2.f},
                          {1, 300, 129, 1.f, 0.f},  {300, 1, 129, 1.f, 0.f},  {40, 70, 0, 1.f, 0.5f}};
    for (Isa isa : cpu_isas()) {
        REQUIRE(set_isa_limit(isa));
        for (int threads : {1, 2}) {
            set_num_threads(threads);
            for (const Case& c : cases)
                for (bool trans_b : {false, true}) {
                    const int64_t lda = c.K + 1, ldb = (trans_b ? c.K : c.N) + 7, ldc = c.N + 9;
                    const auto A = random_vec(static_cast<size_t>(c.M * lda), 3);
                    const auto B = random_vec(static_cast<size_t>((trans_b ? c.N : c.K) * ldb), 4);
                    std::vector<float> C = random_vec(static_cast<size_t>(c.M * ldc), 5);
                    if (c.beta == 0.f) std::fill(C.begin(), C.end(), std::nanf(""));   // must not be read
                    std::vector<float> R = C;
                    if (c.beta == 0.f) std::fill(R.begin(), R.end(), 0.f);
                    gemm(c.M, c.N, c.K, A.data(), lda, B.data(), ldb, trans_b, C.data(), ldc, c.alpha, c.beta);
                    gemm_reference(c.M, c.N, c.K, A.data(), lda, B.data(), ldb, trans_b, R.data(), ldc, c.alpha,
                                   c.beta);
                    expect_close(C.data(), R.data(), c.M, c.N, ldc, c.K,
                                 isa_label(isa, threads) + " M=" + std::to_string(c.M) + " N=" + std::to_string(c.N) +
                                     " K=" + std::to_string(c.K) + " alpha=" + std::to_string(c.alpha) +
                                     " beta=" + std::to_string(c.beta));
                }
        }
    }
}

TEST_CASE("gemm_packed with every epilogue combination") {
    IsaGuard guard;
    struct Case { int64_t M, N, K; };
    const Case cases[] = {{1, 1, 1}, {1, 2048, 256}, {3, 17, 5}, {14, 32, 64}, {15, 33, 300},
                          {29, 64, 147}, {100, 100, 576}, {257, 31, 13}};
    for (Isa isa : cpu_isas()) {
        REQUIRE(set_isa_limit(isa));
        for (int threads : {1, 2}) {
            set_num_threads(threads);
            for (const Case& c : cases) {
                const int64_t lda = c.K + 2, ldw = c.K + 1, ldc = c.N + 3, ldr = c.N + 4;
                const auto A = random_vec(static_cast<size_t>(c.M * lda), 11);
                const auto Wt = random_vec(static_cast<size_t>(c.N * ldw), 12);   // [N, K]
                const auto bias = random_vec(static_cast<size_t>(c.N), 13);
                const auto res = random_vec(static_cast<size_t>(c.M * ldr), 14);
                const PackedMatrix P = pack_weights(Wt.data(), c.N, c.K, ldw);
                CHECK(P.n() == c.N);
                CHECK(P.k() == c.K);
                CHECK(P.isa() == isa);
                std::vector<float> base(static_cast<size_t>(c.M * ldc), 0.f);
                gemm_reference(c.M, c.N, c.K, A.data(), lda, Wt.data(), ldw, true, base.data(), ldc);
                for (int mask = 0; mask < 8; ++mask) {
                    GemmEpilogue ep;
                    ep.bias = (mask & 1) ? bias.data() : nullptr;
                    ep.residual = (mask & 2) ? res.data() : nullptr;
                    ep.ldr = ldr;
                    ep.relu = (mask & 4) != 0;
                    std::vector<float> ref = base;
                    for (int64_t m = 0; m < c.M; ++m)
                        for (int64_t n = 0; n < c.N; ++n) {
                            float v = ref[static_cast<size_t>(m * ldc + n)];
                            if (ep.bias) v += bias[static_cast<size_t>(n)];
                            if (ep.residual) v += res[static_cast<size_t>(m * ldr + n)];
                            if (ep.relu) v = std::max(v, 0.f);
                            ref[static_cast<size_t>(m * ldc + n)] = v;
                        }
                    std::vector<float> C(static_cast<size_t>(c.M * ldc), std::nanf(""));
                    gemm_packed(c.M, A.data(), lda, P, C.data(), ldc, ep);
                    expect_close(C.data(), ref.data(), c.M, c.N, ldc, c.K,
                                 isa_label(isa, threads) + " M=" + std::to_string(c.M) + " N=" + std::to_string(c.N) +
                                     " K=" + std::to_string(c.K) + " epilogue mask=" + std::to_string(mask));
                    if (ep.relu) {
                        bool nonneg = true;
                        for (int64_t m = 0; m < c.M; ++m)
                            for (int64_t n = 0; n < c.N; ++n) nonneg = nonneg && C[static_cast<size_t>(m * ldc + n)] >= 0.f;
                        CHECK(nonneg);
                    }
                }
                // The residual may be the output itself (in-place skip connection).
                std::vector<float> C(static_cast<size_t>(c.M * ldc));
                for (int64_t m = 0; m < c.M; ++m)
                    for (int64_t n = 0; n < c.N; ++n)
                        C[static_cast<size_t>(m * ldc + n)] = res[static_cast<size_t>(m * ldr + n)];
                std::vector<float> ref = base;
                for (int64_t m = 0; m < c.M; ++m)
                    for (int64_t n = 0; n < c.N; ++n)
                        ref[static_cast<size_t>(m * ldc + n)] =
                            std::max(0.f, ref[static_cast<size_t>(m * ldc + n)] + bias[static_cast<size_t>(n)] +
                                              res[static_cast<size_t>(m * ldr + n)]);
                GemmEpilogue ep;
                ep.bias = bias.data();
                ep.residual = C.data();
                ep.ldr = ldc;
                ep.relu = true;
                gemm_packed(c.M, A.data(), lda, P, C.data(), ldc, ep);
                expect_close(C.data(), ref.data(), c.M, c.N, ldc, c.K,
                             isa_label(isa, threads) + " in-place residual M=" + std::to_string(c.M) +
                                 " K=" + std::to_string(c.K));
                // The serial entry point gives the same result.
                std::vector<float> C1(static_cast<size_t>(c.M * ldc), 0.f), C2 = C1;
                gemm_packed(c.M, A.data(), lda, P, C1.data(), ldc);
                gemm_packed_serial(c.M, A.data(), lda, P, C2.data(), ldc);
                expect_close(C1.data(), C2.data(), c.M, c.N, ldc, c.K, "serial vs threaded");
            }
        }
    }
}

TEST_CASE("gemm_packed_rows (rows generated on demand) equals gemm_packed on the stored rows") {
    IsaGuard guard;
    struct Case { int64_t M, N, K; };
    const Case cases[] = {{1, 5, 3}, {13, 64, 147}, {100, 33, 576}, {257, 70, 1100}, {1000, 40, 64}};
    for (Isa isa : cpu_isas()) {
        REQUIRE(set_isa_limit(isa));
        for (int threads : {1, 2}) {
            set_num_threads(threads);
            for (const Case& c : cases) {
                const auto A = random_vec(static_cast<size_t>(c.M * c.K), 41);
                const auto Wt = random_vec(static_cast<size_t>(c.N * c.K), 42);
                const auto bias = random_vec(static_cast<size_t>(c.N), 43);
                const PackedMatrix P = pack_weights(Wt.data(), c.N, c.K, c.K);
                std::vector<int> filled(static_cast<size_t>(c.M), 0);
                const GemmRowFill fill = [&](int64_t m0, int64_t rows, float* dst, int64_t ld) {
                    CHECK(ld >= c.K);
                    for (int64_t r = 0; r < rows; ++r) {
                        ++filled[static_cast<size_t>(m0 + r)];
                        for (int64_t k = 0; k < c.K; ++k) dst[r * ld + k] = A[static_cast<size_t>((m0 + r) * c.K + k)];
                    }
                };
                GemmEpilogue ep;
                ep.bias = bias.data();
                ep.relu = true;
                std::vector<float> C1(static_cast<size_t>(c.M * c.N)), C2(C1.size());
                gemm_packed_rows(c.M, fill, P, C1.data(), c.N, ep);
                gemm_packed(c.M, A.data(), c.K, P, C2.data(), c.N, ep);
                expect_close(C1.data(), C2.data(), c.M, c.N, c.N, c.K,
                             isa_label(isa, threads) + " generated rows M=" + std::to_string(c.M));
                bool every_row = true;
                for (int f : filled) every_row = every_row && f >= 1;
                CHECK(every_row);
            }
        }
    }
}

TEST_CASE("A row strides of 4 KiB multiples (copied to a padded buffer first)") {
    IsaGuard guard;
    struct Case { int64_t M, N, K, lda; };
    const Case cases[] = {{37, 45, 700, 1024}, {29, 64, 1024, 1024}, {15, 33, 300, 2048}, {1, 40, 100, 1024}};
    for (Isa isa : cpu_isas()) {
        REQUIRE(set_isa_limit(isa));
        for (int threads : {1, 2}) {
            set_num_threads(threads);
            for (const Case& c : cases) {
                const auto A = random_vec(static_cast<size_t>(c.M * c.lda), 51);
                const auto Wt = random_vec(static_cast<size_t>(c.N * c.K), 52);
                const auto res = random_vec(static_cast<size_t>(c.M * c.N), 53);
                const PackedMatrix P = pack_weights(Wt.data(), c.N, c.K, c.K);
                std::vector<float> R(static_cast<size_t>(c.M * c.N));
                gemm_reference(c.M, c.N, c.K, A.data(), c.lda, Wt.data(), c.K, true, R.data(), c.N);
                for (size_t i = 0; i < R.size(); ++i) R[i] += res[i];
                GemmEpilogue ep;
                ep.residual = res.data();
                ep.ldr = c.N;
                std::vector<float> C(R.size(), std::nanf(""));
                gemm_packed(c.M, A.data(), c.lda, P, C.data(), c.N, ep);
                expect_close(C.data(), R.data(), c.M, c.N, c.N, c.K,
                             isa_label(isa, threads) + " lda=" + std::to_string(c.lda) + " K=" + std::to_string(c.K));
            }
        }
    }
}

TEST_CASE("pack_weights and pack_weights_kn describe the same B") {
    IsaGuard guard;
    for (Isa isa : cpu_isas()) {
        REQUIRE(set_isa_limit(isa));
        const int64_t N = 45, K = 77, M = 19;
        const auto Wt = random_vec(static_cast<size_t>(N * K), 21);   // [N, K]
        std::vector<float> Bkn(static_cast<size_t>(K * (N + 3)));
        for (int64_t k = 0; k < K; ++k)
            for (int64_t n = 0; n < N; ++n) Bkn[static_cast<size_t>(k * (N + 3) + n)] = Wt[static_cast<size_t>(n * K + k)];
        const PackedMatrix P1 = pack_weights(Wt.data(), N, K, K);
        const PackedMatrix P2 = pack_weights_kn(Bkn.data(), K, N, N + 3);
        REQUIRE(P1.panel_width() == P2.panel_width());
        bool same = true;
        for (int64_t j = 0; j < P1.num_panels(); ++j)
            for (int64_t i = 0; i < K * P1.panel_width(); ++i) same = same && P1.panel(j)[i] == P2.panel(j)[i];
        CHECK(same);
        const auto A = random_vec(static_cast<size_t>(M * K), 22);
        std::vector<float> C(static_cast<size_t>(M * N)), R(C.size());
        gemm_packed(M, A.data(), K, P2, C.data(), N);
        gemm_reference(M, N, K, A.data(), K, Bkn.data(), N + 3, false, R.data(), N);
        expect_close(C.data(), R.data(), M, N, N, K, std::string("kn ") + isa_name(isa));
    }
}

TEST_CASE("a matrix packed for a higher ISA still runs after the limit is lowered") {
    IsaGuard guard;
    const auto isas = cpu_isas();
    const Isa top = isas.back();
    REQUIRE(set_isa_limit(top));
    const int64_t M = 37, N = 70, K = 300;
    const auto Wt = random_vec(static_cast<size_t>(N * K), 31);
    const auto A = random_vec(static_cast<size_t>(M * K), 32);
    const PackedMatrix P = pack_weights(Wt.data(), N, K, K);
    std::vector<float> R(static_cast<size_t>(M * N));
    gemm_reference(M, N, K, A.data(), K, Wt.data(), K, true, R.data(), N);
    for (Isa isa : isas) {
        REQUIRE(set_isa_limit(isa));
        std::vector<float> C(R.size(), std::nanf(""));
        gemm_packed(M, A.data(), K, P, C.data(), N);
        expect_close(C.data(), R.data(), M, N, N, K, std::string("packed for top, run as ") + isa_name(isa));
    }
}

TEST_CASE("degenerate sizes and bad arguments") {
    IsaGuard guard;
    // M or N zero: nothing happens; K zero: C = beta * C.
    std::vector<float> C(6, 2.f);
    gemm(0, 3, 4, nullptr, 4, nullptr, 3, false, C.data(), 3);
    gemm(2, 0, 4, nullptr, 4, nullptr, 1, false, C.data(), 1);
    CHECK(C[0] == 2.f);
    gemm(2, 3, 0, nullptr, 1, nullptr, 3, false, C.data(), 3, 1.f, 0.5f);
    CHECK(C[0] == 1.f);
    CHECK(C[5] == 1.f);
    const PackedMatrix empty;
    CHECK(empty.empty());
    // Invalid strides and null operands throw instead of reading out of bounds.
    std::vector<float> A(12, 1.f), B(12, 1.f);
    CHECK_THROWS_AS(gemm(2, 3, 4, A.data(), 3, B.data(), 3, false, C.data(), 3), std::invalid_argument);
    CHECK_THROWS_AS(gemm(2, 3, 4, A.data(), 4, B.data(), 2, false, C.data(), 3), std::invalid_argument);
    CHECK_THROWS_AS(gemm(2, 3, 4, A.data(), 4, B.data(), 3, true, C.data(), 3), std::invalid_argument);
    CHECK_THROWS_AS(gemm(2, 3, 4, A.data(), 4, B.data(), 3, false, C.data(), 2), std::invalid_argument);
    CHECK_THROWS_AS(gemm(-1, 3, 4, A.data(), 4, B.data(), 3, false, C.data(), 3), std::invalid_argument);
    CHECK_THROWS_AS(pack_weights(nullptr, 3, 4, 4), std::invalid_argument);
    CHECK_THROWS_AS(pack_weights(B.data(), 3, 4, 3), std::invalid_argument);
    const PackedMatrix P = pack_weights(B.data(), 3, 4, 4);
    CHECK_THROWS_AS(gemm_packed(2, A.data(), 3, P, C.data(), 3), std::invalid_argument);
    CHECK_THROWS_AS(gemm_packed(2, A.data(), 4, P, nullptr, 3), std::invalid_argument);
    gemm_packed(2, A.data(), 4, P, C.data(), 3);
    CHECK(C[0] == 4.f);
}
