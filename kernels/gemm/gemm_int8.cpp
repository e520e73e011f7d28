// The int8 GEMMs: argument checks around the shared driver (gemm_driver.h) with the int8 kernel
// traits, the choice of kernel, and the plain reference.
#include "kernels/gemm/gemm_int8.h"

#include <algorithm>
#include <stdexcept>

#include "kernels/gemm/gemm_driver.h"
#include "kernels/gemm/gemm_int8_traits.h"

namespace exot {

using gemm_detail::Int8Gemm;
using Problem = gemm_detail::GemmProblem<Int8Gemm>;

namespace gemm_detail {

Int8Kernel int8_kernel(Isa packed, int width, int qmax) {
    const Isa level = int8_kernel_level();
    const int lv = std::min(static_cast<int>(level), static_cast<int>(packed));
    const CpuFeatures& f = cpu_features();
    if (lv >= static_cast<int>(Isa::Avx512) && f.avx512_vnni && width % 32 == 0) return gemm_int8_kernel_avx512();
    if (lv >= static_cast<int>(Isa::AvxVnni) && f.avx_vnni && width % 16 == 0) return gemm_int8_kernel_avxvnni();
    // The vpmaddubsw kernel only for 7-bit weights (its int16 pair sums saturate otherwise).
    if (lv >= static_cast<int>(Isa::Avx2) && qmax <= 64 && width % 16 == 0) return gemm_int8_kernel_avx2();
    return gemm_int8_kernel_portable();
}

}  // namespace gemm_detail

namespace {

Problem problem(int64_t M, const PackedInt8& B, float* C, int64_t ldc, const GemmEpilogue& ep) {
    Problem p;
    p.M = M;
    p.B = B.panel(0);
    p.K = B.k;
    p.k_words = B.k_quads;
    p.N = B.n;
    p.width = B.width;
    p.isa = B.level;
    p.C = C;
    p.ldc = ldc;
    p.ep = ep;
    p.b_scale = B.scale.data();
    p.b_sum = B.sum.data();
    return p;
}

void check_args(int64_t M, const PackedInt8& B, float* C, int64_t ldc, const GemmEpilogue& ep) {
    if (!gemm_detail::check_output_args("gemm_int8", M, B.n, C, ldc, ep)) return;
    if (ep.residual && ep.residual == C && !gemm_int8_residual_may_be_output(B, ep))
        throw std::invalid_argument("gemm_int8: with post_scale or residual_after_sum the residual may be C only "
                                    "when K is summed in one block");
}

}  // namespace

bool gemm_int8_residual_may_be_output(const PackedInt8& B, const GemmEpilogue& ep) {
    return gemm_detail::residual_may_be_output(problem(0, B, nullptr, 0, ep));
}

void gemm_int8_packed(int64_t M, const float* A, int64_t lda, const PackedInt8& B, float* C, int64_t ldc,
                      const GemmEpilogue& ep, bool allow_threads) {
    check_args(M, B, C, ldc, ep);
    if (M > 0 && B.n > 0 && B.k > 0 && (!A || lda < B.k)) throw std::invalid_argument("gemm_int8: null A or lda < K");
    Problem p = problem(M, B, C, ldc, ep);
    p.A = A;
    p.lda = lda;
    gemm_detail::run_gemm(p, allow_threads);
}

void gemm_int8_packed_coded(int64_t M, const uint8_t* codes, int64_t ld_words, const float* row_scales,
                            const int32_t* row_zeros, const PackedInt8& B, float* C, int64_t ldc, const GemmEpilogue& ep,
                            bool allow_threads) {
    check_args(M, B, C, ldc, ep);
    if (M > 0 && B.n > 0 && B.k > 0 && (!codes || !row_scales || !row_zeros || ld_words < B.k_quads))
        throw std::invalid_argument("gemm_int8_packed_coded: null codes, scales or zero points, or ld_words < K quads");
    Problem p = problem(M, B, C, ldc, ep);
    p.staged = reinterpret_cast<const uint32_t*>(codes);
    p.staged_ld = ld_words;
    p.staged_scales = row_scales;
    p.staged_zeros = row_zeros;
    gemm_detail::run_gemm(p, allow_threads);
}

int64_t int8_coded_row_words(int64_t K) { return Int8Gemm::staged_stride((K + 3) / 4); }

void gemm_int8_direct_conv(const DirectConvA& a, const PackedInt8& B, float* C, int64_t ldc, const GemmEpilogue& ep) {
    const int64_t M = static_cast<int64_t>(a.Ho) * a.Wo;
    check_args(M, B, C, ldc, ep);
    if (!a.in_u8 || !a.seg_offsets || a.seg_len <= 0 || a.seg_len % 4 != 0 || a.cin % 4 != 0 || B.k % a.seg_len != 0 ||
        a.stride <= 0)
        throw std::invalid_argument("gemm_int8_direct_conv: invalid input description");
    Problem p = problem(M, B, C, ldc, ep);
    p.conv = &a;
    gemm_detail::run_gemm(p, true);
}

void gemm_int8_packed_rows(int64_t M, const GemmRowFill& fill, const PackedInt8& B, float* C, int64_t ldc,
                           const GemmEpilogue& ep) {
    if (!fill) throw std::invalid_argument("gemm_int8_packed_rows: empty fill function");
    check_args(M, B, C, ldc, ep);
    Problem p = problem(M, B, C, ldc, ep);
    p.fill = &fill;
    gemm_detail::run_gemm(p, true);
}

void gemm_int8_reference(int64_t M, const float* A, int64_t lda, const PackedInt8& B, float* C, int64_t ldc,
                         const GemmEpilogue& ep) {
    const int64_t K = B.k, N = B.n, KP = B.k_quads * 4;
    std::vector<uint8_t> qa(static_cast<size_t>(std::max<int64_t>(KP, 4)));
    for (int64_t m = 0; m < M; ++m) {
        float sa = 0.f;
        int32_t za = 0;
        if (K > 0) int8_quantize_rows(A + m * lda, lda, 1, K, qa.data(), KP, &sa, &za);
        for (int64_t n = 0; n < N; ++n) {
            float v = 0.f;
            if (K > 0) {
                int32_t acc = 0;
                for (int64_t k = 0; k < K; ++k) acc += static_cast<int32_t>(qa[static_cast<size_t>(k)]) * B.q(k, n);
                const float s = sa * B.scale[static_cast<size_t>(n)];
                v = static_cast<float>(acc - za * B.sum[static_cast<size_t>(n)]) * s;
            }
            if (ep.bias) v += ep.bias[n];
            if (ep.post_scale) v = v * ep.post_scale[n] + ep.post_shift[n];
            if (ep.residual) v += ep.residual[m * ep.ldr + n];
            if (ep.relu) v = std::max(v, 0.f);
            C[m * ldc + n] = v;
        }
    }
}

}  // namespace exot
