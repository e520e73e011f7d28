// How a GemmEpilogue (gemm.h) is spread over the K blocks of a product, for every element type:
// the first block's store starts from zero (or beta * C) and adds the bias, and the residual
// unless it follows the sum; later blocks add to C; the last one applies the affine step
// (post_scale, post_shift), the residual after the sum, and the relu. The int8 kernels
// dequantise each block's int32 sums in their store before this share (gemm_tile.h, Int8Tile).
#pragma once

#include <cstdint>

#include "kernels/gemm/gemm.h"

namespace exot {
namespace gemm_detail {

// The part of the epilogue one K block's stores apply; column pointers at column 0.
struct BlockEpilogue {
    float alpha = 1.f, beta = 0.f;
    bool load_c = false;
    const float* bias = nullptr;
    const float* post_scale = nullptr;
    const float* post_shift = nullptr;
    const float* residual = nullptr;   // row 0, row stride ldr
    int64_t ldr = 0;
    bool relu = false;
};

// C = alpha * A * B (+ beta * C) and then ep; the block is the sum's first and/or last.
BlockEpilogue block_epilogue(const GemmEpilogue& ep, float alpha, float beta, bool first, bool last);

// Whether the residual is read by the last K block's store rather than the first one's.
inline bool residual_after_sum(const GemmEpilogue& ep) { return ep.post_scale != nullptr || ep.residual_after_sum; }

// K == 0: the product is zero; only beta * C and the epilogue remain.
// The checks every packed product makes of C and the epilogue, with `what` ("gemm_packed")
// leading the messages; false when there is nothing to compute (M or N is 0).
bool check_output_args(const char* what, int64_t M, int64_t N, const float* C, int64_t ldc, const GemmEpilogue& ep);

void epilogue_on_zero_product(int64_t M, int64_t N, float* C, int64_t ldc, float beta, const GemmEpilogue& ep);

}  // namespace gemm_detail
}  // namespace exot
