// The benchmark's baseline path: every GEMM and convolution of the graphs through OpenBLAS
// cblas_sgemm, convolutions over a materialised im2col (1x1 stride 1 read in place), and the
// epilogue (bias, batch norm, residual, relu) as one plain pass over the product. The rest of
// the graph (attention, norms, pooling, the OOD head's other steps) keeps our kernels, so the
// ratio of the two runs is the ratio of the GEMM engines on the same shapes.
//
// OpenBLAS wants B unpacked: each packed weight matrix is copied back to [K, N] on first use
// (during warm-up) and kept until the baseline is removed.
#pragma once

#include <string>

namespace exot {

// Whether this binary was linked with OpenBLAS (the static build may not be).
bool openblas_baseline_available();

// Installs the baseline as the GEMM substitute for its lifetime, with OpenBLAS on `threads`
// threads (openblas_set_num_threads). Throws std::runtime_error when unavailable. Create and
// destroy it only while nothing computes; one at a time.
class ScopedOpenBlasBaseline {
public:
    explicit ScopedOpenBlasBaseline(int threads);
    ~ScopedOpenBlasBaseline();
    ScopedOpenBlasBaseline(const ScopedOpenBlasBaseline&) = delete;
    ScopedOpenBlasBaseline& operator=(const ScopedOpenBlasBaseline&) = delete;

    // "OpenBLAS 0.3.21 ..., core Haswell, 2 threads" (openblas_get_config / get_corename).
    std::string description() const;
};

}  // namespace exot
