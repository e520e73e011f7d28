// A process-wide substitute for the GEMM-based kernels. While one is installed, gemm_packed,
// gemm and conv2d_nhwc hand their work to it instead of our microkernels, so the same graphs
// run through another library (the benchmark's OpenBLAS baseline, bench/openblas_baseline.h)
// and the speed-up is a ratio measured in one run. Every other kernel stays ours.
#pragma once

#include <cstdint>

#include "kernels/conv/conv2d.h"
#include "kernels/gemm/gemm.h"

namespace exot {

struct GemmSubstitute {
    // The contracts of gemm_packed, gemm and conv2d_nhwc (scratch is the substitute's own).
    void (*gemm_packed)(int64_t M, const float* A, int64_t lda, const PackedMatrix& B, float* C, int64_t ldc,
                        const GemmEpilogue& ep);
    void (*gemm)(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
                 bool trans_b, float* C, int64_t ldc, float alpha, float beta);
    void (*conv2d)(const Conv2dLayer& c, const float* in, int H, int W, float* out, const float* residual, bool relu);
};

// null restores our kernels. Install or remove only while no thread computes.
void set_gemm_substitute(const GemmSubstitute* substitute_or_null);
const GemmSubstitute* gemm_substitute();

}  // namespace exot
