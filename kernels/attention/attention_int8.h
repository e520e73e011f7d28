// Multi-head attention with int8 products (precision int8): the two matrix products of each head
// run on the int8 GEMM (kernels/gemm/gemm_int8.h), the softmax stays fp32.
//
//   scores = Q_h . K_h^T: Q's rows coded per (query, head) as the GEMM codes any A row (dynamic,
//            asymmetric uint8); K_h coded per key, symmetric int8 (a key is a "weight column"),
//            with the 1/sqrt(head_dim) scale folded into its column scales;
//   E      = exp(scores + mask bias - row max) in fp32, row by row: the softmax's numerators,
//            in (0, 1] with 1 the row's largest (a polynomial exp accurate to 4e-5, enough
//            for 8-bit codes: x86/attention_codes.h);
//   out_h  = (E . V_h) / row sum of E: E coded as round(255 e) (zero point 0, so code 255 is
//            the row's largest weight), V_h coded per channel, symmetric int8, and 1 / (255 sum)
//            the row's scale in the GEMM's dequantisation.
//
// Why per key and per channel: those are the GEMM's per-column scales, so one outlier key or
// channel costs no resolution elsewhere; both are coded once per call, shared by every query tile.
// What it costs in accuracy: a weight below 1/510 of its row's largest rounds to 0, and each
// product carries int8 rounding on both sides (measured in tests/kernels/test_attention_int8.cpp
// and on the fixture clip, tests/parity/fixture_int8_drift.cpp).
#pragma once

#include <cstdint>

namespace exot {

// Same arguments and semantics as attention() (kernels/attention/attention.h), including a zero
// row for a query whose keys are all masked and out aliasing q. Queries of fewer than 8 rows
// (the decoder) run the fp32 kernel: a tile of one row would use a fraction of the int8 kernel.
// Work is spread over current_pool() by (head, query tile); K and V are coded once per head.
void attention_int8(int64_t L, int64_t S, int heads, int head_dim, const float* q, int64_t ldq, const float* k,
                    int64_t ldk, const float* v, int64_t ldv, const uint8_t* key_padding_mask_or_null, float scale,
                    float* out, int64_t ldo);

// The same arithmetic in plain loops (int8_quantize_rows for Q, the symmetric per-column codes
// for K and V, exact integer sums, the numerators (libm exp) and their sum in double); for tests. Queries of fewer than 8
// rows are coded too (unlike attention_int8), so tests can check the coding on tiny shapes.
void attention_int8_reference(int64_t L, int64_t S, int heads, int head_dim, const float* q, int64_t ldq,
                              const float* k, int64_t ldk, const float* v, int64_t ldv,
                              const uint8_t* key_padding_mask_or_null, float scale, float* out, int64_t ldo);

}  // namespace exot
