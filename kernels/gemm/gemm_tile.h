// The interface between the GEMM driver (gemm_driver.h) and its microkernels, for every
// element type: one register tile C[mr x nr] over one K block, with the block's share of the
// epilogue applied in the kernel's store, so C is written once per K block.
//
// K is counted in words: a word of A or B holds kKPerWord consecutive k (fp32: 1 float; bf16:
// a pair for vdpbf16ps; int8: 4 for vpdpbusd), and a K block is kc words.
// Plain data only: this header is included by translation units built for different ISAs.
#pragma once

#include <cstdint>

namespace exot {
namespace gemm_detail {

template <typename AWord, typename BWord>
struct GemmTileOf {
    int64_t kc = 0;                 // K-block length in words (>= 1)
    // A read in place: word (r, k) of the tile is a[r * lda + k], or, when a_seg is set,
    // a[r * lda + a_seg[k / a_seg_len] / kKPerWord + k % a_seg_len]: K is a run of segments of
    // a_seg_len contiguous words each at its own offset (given in A elements; a direct
    // convolution reads one segment of channels per kernel tap straight from the padded
    // input; kc is a multiple of a_seg_len).
    const AWord* a = nullptr;
    int64_t lda = 0;                // in words
    const int64_t* a_seg = nullptr;
    int64_t a_seg_len = 0;
    // B panel slice: word (k, j) is b[k * b_stride + j], b_stride = the panel width.
    const BWord* b = nullptr;
    int64_t b_stride = 0;
    float* c = nullptr;
    int64_t ldc = 0;
    int mr = 0, nr = 0;             // valid rows (<= kernel mr) and columns (<= b_stride)
    // The block's epilogue (see block_epilogue in gemm_epilogue.h, which sets it):
    // v = alpha * acc (+ beta * C if load_c) (+ bias[j]) (then v * post_scale[j] + post_shift[j])
    // (+ residual[r * ldr + j]), relu, store.
    float alpha = 1.f;
    bool load_c = false;
    float beta = 0.f;
    const float* bias = nullptr;
    const float* post_scale = nullptr;   // both or neither
    const float* post_shift = nullptr;
    const float* residual = nullptr;
    int64_t ldr = 0;
    bool relu = false;
    // Every output's products summed strictly in k order, one chain (GemmEpilogue::k_block
    // was given): a kernel may not split the chain for speed.
    bool in_order = false;
};

template <typename Tile>
struct GemmKernelOf {
    int mr;          // register-tile rows
    int min_panel;   // the B panel width it needs at least (it handles multiples of it)
    void (*run)(const Tile&);
};

// fp32: A and B as floats.
using GemmTile = GemmTileOf<float, float>;
using GemmKernel = GemmKernelOf<GemmTile>;

// bf16: a word is a pair of bf16 values (low half = even k). The staged A rows are written as
// bf16 elements, so kernels read A words through Bf16Pair, which may alias them (a typedef
// with an attribute cannot be a template argument, hence plain uint32_t in the tile).
typedef uint32_t Bf16Pair __attribute__((__may_alias__));
using Bf16Tile = GemmTileOf<uint32_t, uint32_t>;
using Bf16Kernel = GemmKernelOf<Bf16Tile>;

// int8: an A word is 4 uint8 (k = 4q..4q+3, lowest byte first; x = a_scale * (byte - a_zero)),
// a B word 4 int8 of one column. A kernel sums the products exactly in int32 and converts the
// tile in its store: v = float(acc - a_zero[r] * b_sum[j]) * (a_scale[r] * b_scale[j]), then the
// epilogue above. b_sum (B's column sums, for the rows' zero points) is set on the first K block
// only; later blocks add their products to C. A row whose scale is NaN (a non-finite input)
// gives NaN.
typedef uint32_t U8Quad __attribute__((__may_alias__));
struct Int8Tile : GemmTileOf<uint32_t, uint32_t> {
    const float* a_scale = nullptr;   // [mr] the rows' scales
    const int32_t* a_zero = nullptr;  // [mr] the rows' zero points (0..255)
    const float* b_scale = nullptr;   // [nr] the columns' scales
    const int32_t* b_sum = nullptr;   // [nr] or null (not the first K block)
};
using Int8Kernel = GemmKernelOf<Int8Tile>;

}  // namespace gemm_detail
}  // namespace exot
