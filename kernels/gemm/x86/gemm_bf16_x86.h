// Internal interface between the bf16 GEMM driver (kernels/gemm/gemm_bf16.cpp) and its
// microkernels (gemm_bf16_avx512.cpp and the portable one in the driver).
//
// A microkernel computes one register tile C[mr x nr] over one block of k pairs and applies
// the part of the epilogue that belongs to that block: the first block starts from zero and
// adds the bias (and the residual when it joins the sum), later blocks add to C, and the last
// one finishes with the batch norm, the residual after the sum and the relu.
#pragma once

#include <cstdint>

namespace exot {
namespace gemm_bf16_detail {

// A pair of bf16 values read as one 32-bit word. The staged A rows are written as bf16
// elements and read as pairs, so the word type may alias them.
typedef uint32_t Bf16Pair __attribute__((__may_alias__));

struct Bf16Tile {
    int64_t kp = 0;                 // k pairs in this block (>= 1)
    // A: the pair (r, p) of the tile (bf16 A[r][2p], A[r][2p+1], low half first) is a[r * lda + p].
    // With a_seg (a direct convolution): the block is kp / a_seg_pairs segments of a_seg_pairs
    // pairs, segment s starting at a + a_seg[s] / 2 (offsets in bf16 elements, even).
    const Bf16Pair* a = nullptr;
    int64_t lda = 0;                // in 32-bit words
    const int64_t* a_seg = nullptr;
    int64_t a_seg_pairs = 0;
    // B panel slice: the pair (p, j) is b[p * 32 + j].
    const uint32_t* b = nullptr;
    float* c = nullptr;
    int64_t ldc = 0;
    int mr = 0, nr = 0;             // valid rows (<= kernel mr) and columns (<= 32)
    bool first = true, last = true;
    const float* bias = nullptr;            // first block: + bias[j]
    const float* residual_first = nullptr;  // first block: + residual_first[r * ldr + j]
    const float* post_scale = nullptr;      // last block: v * post_scale[j] + post_shift[j]
    const float* post_shift = nullptr;
    const float* residual_last = nullptr;   // last block: + residual_last[r * ldr + j]
    int64_t ldr = 0;
    bool relu = false;                      // last block
};

using Bf16TileFn = void (*)(const Bf16Tile&);

struct Bf16Kernel {
    int mr;
    Bf16TileFn run;
};

Bf16Kernel gemm_bf16_kernel_avx512();   // 14 x 32, vdpbf16ps

// Overrides the driver's blocking for measurements (values <= 0 keep the current one).
void set_gemm_bf16_blocking(int64_t kc_pairs, int64_t mc, int64_t nc);

// AVX512_BF16 conversion of rows (see bf16_convert_rows in gemm_bf16.h).
void bf16_convert_rows_avx512(const float* src, int64_t lds, int64_t rows, int64_t K, uint16_t* dst, int64_t ldd);

// The epilogue on one value of the tile (the portable kernel, and the reference's order).
inline float bf16_tile_finish(const Bf16Tile& t, int r, int j, float acc) {
    float v = acc;
    if (t.first) {
        if (t.bias) v += t.bias[j];
        if (t.residual_first) v += t.residual_first[r * t.ldr + j];
    } else {
        v += t.c[r * t.ldc + j];
    }
    if (t.last) {
        if (t.post_scale) v = v * t.post_scale[j] + t.post_shift[j];
        if (t.residual_last) v += t.residual_last[r * t.ldr + j];
        if (t.relu) v = v > 0.f ? v : 0.f;
    }
    return v;
}

}  // namespace gemm_bf16_detail
}  // namespace exot
