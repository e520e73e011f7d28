#include "kernels/conv/gemm_kernel_set.h"

namespace exot {
namespace {

void ours_gemm_packed(int64_t M, const float* A, int64_t lda, const PackedMatrix& B, float* C, int64_t ldc,
                      const GemmEpilogue& ep) {
    gemm_packed(M, A, lda, B, C, ldc, ep);
}

void ours_gemm(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb, bool trans_b,
               float* C, int64_t ldc, float alpha, float beta) {
    gemm(M, N, K, A, lda, B, ldb, trans_b, C, ldc, alpha, beta);
}

const GemmKernelSet kOurs{&ours_gemm_packed, &ours_gemm, &conv2d_nhwc, &conv2d_residual_may_be_output};

}  // namespace

const GemmKernelSet& our_gemm_kernels() { return kOurs; }

}  // namespace exot
