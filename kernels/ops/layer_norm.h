// LayerNorm over the last dimension, optionally fused with the residual add before it
// (the transformer's "norm(x + residual)").
#pragma once

#include <cstdint>

namespace exot {

// out[r, :] = (t - mean) / sqrt(var + eps) * gamma + beta with t = x[r, :] (+ residual[r, :]),
// biased variance over C values, as torch.nn.LayerNorm. residual may be null; out may alias x
// (or residual). Mean, then variance around it (two passes; float vector partial sums on the SIMD
// paths, double on the portable one); rows are spread over current_pool().
void layer_norm(int64_t rows, int64_t C, const float* x, const float* residual_or_null, const float* gamma,
                const float* beta, float eps, float* out);
// Plain version: mean and variance accumulated in double.
void layer_norm_reference(int64_t rows, int64_t C, const float* x, const float* residual_or_null,
                          const float* gamma, const float* beta, float eps, float* out);

}  // namespace exot
