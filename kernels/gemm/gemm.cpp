// The fp32 GEMMs: argument checks around the shared driver (gemm_driver.h) with the fp32
// kernel traits, the general GEMM (B packed per call), and the plain reference.
#include "kernels/gemm/gemm.h"

#include <algorithm>
#include <stdexcept>

#include "engine/scratch.h"
#include "kernels/gemm/gemm_bf16.h"
#include "kernels/gemm/gemm_driver.h"
#include "kernels/gemm/gemm_int8.h"
#include "kernels/gemm/gemm_fp32_traits.h"
#include "kernels/gemm/gemm_pack.h"

namespace exot {

using gemm_detail::Fp32Gemm;
using Problem = gemm_detail::GemmProblem<Fp32Gemm>;

namespace {

Problem problem(int64_t M, const PackedMatrix& B, float* C, int64_t ldc, const GemmEpilogue& ep) {
    Problem p;
    p.M = M;
    p.B = B.empty() ? nullptr : B.panel(0);
    p.K = p.k_words = B.k();
    p.N = B.n();
    p.width = B.panel_width();
    p.isa = B.isa();
    p.C = C;
    p.ldc = ldc;
    p.ep = ep;
    return p;
}

// A is checked by the caller (it is absent when rows are generated).
void check_packed_args(int64_t M, const PackedMatrix& B, float* C, int64_t ldc, const GemmEpilogue& ep) {
    if (!gemm_detail::check_output_args("gemm_packed", M, B.n(), C, ldc, ep)) return;
    if (ep.residual == C && !gemm_residual_may_be_output(B, ep, ldc))
        throw std::invalid_argument("gemm_packed: the residual may be C only with ldr == ldc, and with post_scale or "
                                    "residual_after_sum only when K is summed in one block");
}

void packed_impl(int64_t M, const float* A, int64_t lda, const PackedMatrix& B, float* C, int64_t ldc,
                 const GemmEpilogue& ep, bool threads) {
    check_packed_args(M, B, C, ldc, ep);
    if (M > 0 && B.n() > 0 && B.k() > 0 && (!A || lda < B.k()))
        throw std::invalid_argument("gemm_packed: null A or lda < K");
    if (B.bf16()) return gemm_bf16_packed(M, A, lda, *B.bf16(), C, ldc, ep, threads);
    if (B.int8()) return gemm_int8_packed(M, A, lda, *B.int8(), C, ldc, ep, threads);
    Problem p = problem(M, B, C, ldc, ep);
    p.A = A;
    p.lda = lda;
    gemm_detail::run_gemm(p, threads);
}

void general_impl(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
                  bool trans_b, float* C, int64_t ldc, float alpha, float beta, bool threads) {
    gemm_detail::check_dims("gemm", M, N, K);
    if (M == 0 || N == 0) return;
    if (!C || ldc < N) throw std::invalid_argument("gemm: null C or ldc < N");
    if (K > 0) {
        if (!A || lda < K) throw std::invalid_argument("gemm: null A or lda < K");
        if (!B || ldb < (trans_b ? K : N)) throw std::invalid_argument("gemm: null B or ldb too small");
    }
    const Isa isa = active_isa();
    const int width = PackedMatrix::panel_width_for(isa);
    const int64_t panels = (N + width - 1) / width;
    // B packed per call into this thread's buffer.
    thread_local ScratchBuffer packed_b;
    float* bbuf = packed_b.get<float>(static_cast<size_t>(std::max<int64_t>(1, panels * K * width)));
    if (K > 0) gemm_detail::pack_panels(bbuf, B, K, N, ldb, trans_b, width, 0, panels);
    Problem p;
    p.M = M;
    p.A = A;
    p.lda = lda;
    p.B = bbuf;
    p.K = p.k_words = alpha == 0.f ? 0 : K;   // alpha == 0: C = beta * C, without 0 * inf surprises
    p.N = N;
    p.width = width;
    p.isa = isa;
    p.C = C;
    p.ldc = ldc;
    p.alpha = alpha;
    p.beta = beta;
    gemm_detail::run_gemm(p, threads);
}

}  // namespace

void gemm_packed(int64_t M, const float* A, int64_t lda, const PackedMatrix& B, float* C, int64_t ldc,
                 const GemmEpilogue& ep) {
    packed_impl(M, A, lda, B, C, ldc, ep, true);
}

void gemm_packed_serial(int64_t M, const float* A, int64_t lda, const PackedMatrix& B, float* C, int64_t ldc,
                        const GemmEpilogue& ep) {
    packed_impl(M, A, lda, B, C, ldc, ep, false);
}

void gemm_packed_rows(int64_t M, const GemmRowFill& fill, const PackedMatrix& B, float* C, int64_t ldc,
                      const GemmEpilogue& ep) {
    if (!fill) throw std::invalid_argument("gemm_packed_rows: empty fill function");
    check_packed_args(M, B, C, ldc, ep);
    if (B.bf16()) return gemm_bf16_packed_rows(M, fill, *B.bf16(), C, ldc, ep);
    if (B.int8()) return gemm_int8_packed_rows(M, fill, *B.int8(), C, ldc, ep);
    Problem p = problem(M, B, C, ldc, ep);
    p.fill = &fill;
    gemm_detail::run_gemm(p, true);
}

bool gemm_residual_may_be_output(const PackedMatrix& B, const GemmEpilogue& ep, int64_t ldc) {
    if (ep.ldr != ldc) return false;
    if (B.bf16()) return gemm_bf16_residual_may_be_output(*B.bf16(), ep);
    if (B.int8()) return gemm_int8_residual_may_be_output(*B.int8(), ep);
    return gemm_detail::residual_may_be_output(problem(0, B, nullptr, ldc, ep));
}

void gemm_packed_direct_conv(const DirectConvA& a, const PackedMatrix& B, float* C, int64_t ldc,
                             const GemmEpilogue& ep) {
    const int64_t M = static_cast<int64_t>(a.Ho) * a.Wo;
    if (B.bf16()) return gemm_bf16_direct_conv(a, *B.bf16(), C, ldc, ep);
    if (B.int8()) return gemm_int8_direct_conv(a, *B.int8(), C, ldc, ep);
    check_packed_args(M, B, C, ldc, ep);
    if (!a.in || !a.seg_offsets || a.seg_len <= 0 || B.k() % a.seg_len != 0 || a.stride <= 0 || a.cin <= 0)
        throw std::invalid_argument("gemm_packed_direct_conv: invalid input description");
    if (ep.k_block > 0 && (ep.k_block % a.seg_len != 0 || (ep.k_first > 0 && ep.k_first % a.seg_len != 0)))
        throw std::invalid_argument("gemm_packed_direct_conv: K blocks must be whole segments");
    Problem p = problem(M, B, C, ldc, ep);
    p.conv = &a;
    gemm_detail::run_gemm(p, true);
}

void gemm(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
          bool trans_b, float* C, int64_t ldc, float alpha, float beta) {
    general_impl(M, N, K, A, lda, B, ldb, trans_b, C, ldc, alpha, beta, true);
}

void gemm_serial(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
                 bool trans_b, float* C, int64_t ldc, float alpha, float beta) {
    general_impl(M, N, K, A, lda, B, ldb, trans_b, C, ldc, alpha, beta, false);
}

void gemm_reference(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
                    bool trans_b, float* C, int64_t ldc, float alpha, float beta) {
    for (int64_t m = 0; m < M; ++m) {
        for (int64_t n = 0; n < N; ++n) {
            double s = 0.0;
            for (int64_t k = 0; k < K; ++k) {
                const double b = trans_b ? B[n * ldb + k] : B[k * ldb + n];
                s += static_cast<double>(A[m * lda + k]) * b;
            }
            double v = static_cast<double>(alpha) * s;
            if (beta != 0.f) v += static_cast<double>(beta) * C[m * ldc + n];
            C[m * ldc + n] = static_cast<float>(v);
        }
    }
}

}  // namespace exot
