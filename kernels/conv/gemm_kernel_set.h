// The GEMM-based kernels a model's graphs call, picked once when the graphs are built (each
// node keeps the function it was built with): ours, or another library's with the same
// contracts, so the same graphs run through either in one process (the benchmark's OpenBLAS
// baseline, bench/openblas_baseline.h, and the speed-up is a ratio measured in one run).
// Every other kernel stays ours.
#pragma once

#include <cstdint>

#include "kernels/conv/conv2d.h"
#include "kernels/gemm/gemm.h"

namespace exot {

struct GemmKernelSet {
    // The contracts of gemm_packed, gemm and conv2d_nhwc (a substitute may ignore scratch).
    void (*gemm_packed)(int64_t M, const float* A, int64_t lda, const PackedMatrix& B, float* C, int64_t ldc,
                        const GemmEpilogue& ep);
    void (*gemm)(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
                 bool trans_b, float* C, int64_t ldc, float alpha, float beta);
    void (*conv2d)(const Conv2dLayer& c, const float* in, int H, int W, float* out, const float* residual, bool relu,
                   float* scratch);
    // conv2d_residual_may_be_output for this set's conv2d (a substitute may promise nothing).
    bool (*conv2d_residual_may_be_output)(const Conv2dLayer& c, int H, int W);
};

// gemm_packed, gemm, conv2d_nhwc and conv2d_residual_may_be_output.
const GemmKernelSet& our_gemm_kernels();

}  // namespace exot
