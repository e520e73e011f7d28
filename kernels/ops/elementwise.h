// Elementwise kernels over contiguous float arrays. Each picks the AVX-512, AVX2 or portable
// body at run time (exot::active_isa()) and splits long arrays over current_pool().
#pragma once

#include <cstdint>

namespace exot {

// out = a + b; out may alias a or b.
void add(const float* a, const float* b, float* out, int64_t n);
// out = max(x, 0); out may alias x. A NaN input gives 0 on the SIMD paths (PyTorch keeps NaN).
void relu(const float* x, float* out, int64_t n);
// out = 1 / (1 + exp(-x)); out may alias x.
void sigmoid(const float* x, float* out, int64_t n);
// out[r*C + c] = x[r*C + c] * row_scale[r]; out may alias x.
void scale_rows(int64_t rows, int64_t C, const float* x, const float* row_scale, float* out);
// out = exp(x) with the vectorised exp the softmax kernels use (about 1 ulp against expf);
// exposed so its accuracy can be tested directly. out may alias x.
void exponential(const float* x, float* out, int64_t n);

}  // namespace exot
