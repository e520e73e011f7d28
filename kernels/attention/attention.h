// Multi-head scaled dot-product attention over already projected q, k, v (what
// torch.nn.MultiheadAttention does between its input and output projections), batch 1.
#pragma once

#include <cstdint>

namespace exot {

// Rows are tokens: q is [L, ldq], k is [S, ldk], v is [S, ldv], out is [L, ldo]; head h uses
// columns [h*head_dim, (h+1)*head_dim) of each, so q, k and v may be column slices of one
// packed QKV buffer. For every head and query row:
//   score[s] = (q_h / (1 / scale)) . k_h[s] (q divided first, rounded as PyTorch's
//   q / sqrt(head_dim)), or -inf where key_padding_mask[s] != 0;
//   out_h = softmax(score) . v_h.
// A query whose keys are all masked (or S == 0) gets a zero row; PyTorch would give NaN.
// The mask may be null (no padding). out may be q itself (same rows and ld) but must not
// overlap k or v. Fused: scores exist only for one (head, query tile) at a time in per-thread
// scratch; work is spread over current_pool() by (head, query tile).
void attention(int64_t L, int64_t S, int heads, int head_dim, const float* q, int64_t ldq, const float* k,
               int64_t ldk, const float* v, int64_t ldv, const uint8_t* key_padding_mask_or_null, float scale,
               float* out, int64_t ldo);

// The argument checks of attention() (std::invalid_argument naming op), shared with
// attention_int8.
void attention_check_args(int64_t L, int64_t S, int heads, int head_dim, const float* q, int64_t ldq, const float* k,
                          int64_t ldk, const float* v, int64_t ldv, const float* out, int64_t ldo, const char* op);

// Naive version with double accumulation, same semantics; for tests.
void attention_reference(int64_t L, int64_t S, int heads, int head_dim, const float* q, int64_t ldq,
                         const float* k, int64_t ldk, const float* v, int64_t ldv,
                         const uint8_t* key_padding_mask_or_null, float scale, float* out, int64_t ldo);

}  // namespace exot
