// The STARK corner head's soft-argmax: the expected (x, y) of a softmax over a score map.
#pragma once

namespace exot {

// p = softmax over all H*W scores (row-major [H, W]); x = sum p[r, c] * c * cell,
// y = sum p[r, c] * r * cell. prob_out (H*W floats) receives p when not null.
// The probabilities come from softmax_rows; the two expectations are summed in double.
void soft_argmax(const float* scores, int H, int W, float cell, float* x, float* y, float* prob_out);
// Plain version: softmax and sums in double.
void soft_argmax_reference(const float* scores, int H, int W, float cell, float* x, float* y, float* prob_out);

}  // namespace exot
