// Row softmax over the last dimension, max-subtracted, float exp, normalised by 1/sum (the
// same steps as PyTorch's CPU softmax over the last dim).
#pragma once

#include <cstdint>

namespace exot {

// out[r, :] = softmax(x[r, :]) over n values per row; out may alias x. Rows are spread over
// current_pool(). A row that is entirely -inf gives NaN, as in PyTorch.
void softmax_rows(int64_t rows, int64_t n, const float* x, float* out);
// Plain version with double accumulation and std::exp in double.
void softmax_rows_reference(int64_t rows, int64_t n, const float* x, float* out);

}  // namespace exot
