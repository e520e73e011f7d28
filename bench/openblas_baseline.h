// The benchmark's baseline path: every GEMM and convolution of the graphs through OpenBLAS
// cblas_sgemm, convolutions over a materialised im2col (1x1 stride 1 read in place), and the
// epilogue (bias, batch norm, residual, relu) as one plain pass over the product. The rest of
// the graph (attention, norms, pooling, the OOD head's other steps) keeps our kernels, so the
// ratio of the two runs is the ratio of the GEMM engines on the same shapes.
//
// OpenBLAS wants B unpacked: each packed weight matrix is copied back to [K, N] on first use
// (during warm-up) and kept until the baseline is destroyed.
//
// It is a GemmKernelSet (kernels/conv/gemm_kernel_set.h): a network built with it
// (TrackerOptions::gemm_kernels) calls it from every GEMM and convolution node.
#pragma once

#include <string>

#include "kernels/conv/gemm_kernel_set.h"

namespace exot {

// Whether this binary was linked with OpenBLAS (the static build may not be).
bool openblas_baseline_available();

// The baseline with OpenBLAS on `threads` threads (openblas_set_num_threads); its kernels are
// valid while it lives. Throws std::runtime_error when unavailable. Create and destroy it only
// while nothing computes; one at a time.
class ScopedOpenBlasBaseline {
public:
    explicit ScopedOpenBlasBaseline(int threads);
    ~ScopedOpenBlasBaseline();
    ScopedOpenBlasBaseline(const ScopedOpenBlasBaseline&) = delete;
    ScopedOpenBlasBaseline& operator=(const ScopedOpenBlasBaseline&) = delete;

    // "OpenBLAS 0.3.21 ..., core Haswell, 2 threads" (openblas_get_config / get_corename).
    std::string description() const;

    // The baseline's GEMM, general GEMM and convolution, for networks built while it lives.
    const GemmKernelSet& kernels() const;
};

}  // namespace exot
