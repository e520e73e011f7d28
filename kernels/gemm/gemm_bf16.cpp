// The bf16 GEMMs: argument checks around the shared driver (gemm_driver.h) with the bf16
// kernel traits, and the plain reference.
#include "kernels/gemm/gemm_bf16.h"

#include <algorithm>
#include <stdexcept>

#include "kernels/gemm/gemm_bf16_traits.h"
#include "kernels/gemm/gemm_driver.h"

namespace exot {

using gemm_detail::Bf16Gemm;
using Problem = gemm_detail::GemmProblem<Bf16Gemm>;

namespace {

Problem problem(int64_t M, const PackedBf16& B, float* C, int64_t ldc, const GemmEpilogue& ep) {
    Problem p;
    p.M = M;
    p.B = B.panel(0);
    p.K = B.k;
    p.k_words = B.k_pairs;
    p.N = B.n;
    p.width = PackedBf16::kWidth;
    p.C = C;
    p.ldc = ldc;
    p.ep = ep;
    return p;
}

void check_args(int64_t M, const PackedBf16& B, float* C, int64_t ldc, const GemmEpilogue& ep) {
    if (!gemm_detail::check_output_args("gemm_bf16", M, B.n, C, ldc, ep)) return;
    if (ep.residual && ep.residual == C && !gemm_bf16_residual_may_be_output(B, ep))
        throw std::invalid_argument("gemm_bf16: with post_scale or residual_after_sum the residual may be C only "
                                    "when K is summed in one block");
}

}  // namespace

bool gemm_bf16_residual_may_be_output(const PackedBf16& B, const GemmEpilogue& ep) {
    return gemm_detail::residual_may_be_output(problem(0, B, nullptr, 0, ep));
}

void gemm_bf16_packed(int64_t M, const float* A, int64_t lda, const PackedBf16& B, float* C, int64_t ldc,
                      const GemmEpilogue& ep, bool allow_threads) {
    check_args(M, B, C, ldc, ep);
    if (M > 0 && B.n > 0 && B.k > 0 && (!A || lda < B.k)) throw std::invalid_argument("gemm_bf16: null A or lda < K");
    Problem p = problem(M, B, C, ldc, ep);
    p.A = A;
    p.lda = lda;
    gemm_detail::run_gemm(p, allow_threads);
}

void gemm_bf16_packed_rows(int64_t M, const GemmRowFill& fill, const PackedBf16& B, float* C, int64_t ldc,
                           const GemmEpilogue& ep) {
    if (!fill) throw std::invalid_argument("gemm_bf16_packed_rows: empty fill function");
    check_args(M, B, C, ldc, ep);
    Problem p = problem(M, B, C, ldc, ep);
    p.fill = &fill;
    gemm_detail::run_gemm(p, true);
}

void gemm_bf16_direct_conv(const DirectConvA& a, const PackedBf16& B, float* C, int64_t ldc, const GemmEpilogue& ep) {
    const int64_t M = static_cast<int64_t>(a.Ho) * a.Wo;
    check_args(M, B, C, ldc, ep);
    if (!a.in_bf16 || !a.seg_offsets || a.seg_len <= 0 || a.seg_len % 2 != 0 || a.cin % 2 != 0 || B.k % a.seg_len != 0 ||
        a.stride <= 0)
        throw std::invalid_argument("gemm_bf16_direct_conv: invalid input description");
    Problem p = problem(M, B, C, ldc, ep);
    p.conv = &a;
    gemm_detail::run_gemm(p, true);
}

void gemm_bf16_reference(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
                         float* C, int64_t ldc, const GemmEpilogue& ep) {
    for (int64_t m = 0; m < M; ++m)
        for (int64_t n = 0; n < N; ++n) {
            double s = 0.0;
            for (int64_t k = 0; k < K; ++k)
                s += static_cast<double>(bf16_round(A[m * lda + k])) * static_cast<double>(bf16_round(B[k * ldb + n]));
            float v = static_cast<float>(s);
            if (ep.bias) v += ep.bias[n];
            if (ep.post_scale) v = v * ep.post_scale[n] + ep.post_shift[n];
            if (ep.residual) v += ep.residual[m * ep.ldr + n];
            if (ep.relu) v = std::max(v, 0.f);
            C[m * ldc + n] = v;
        }
}

}  // namespace exot
