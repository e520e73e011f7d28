// Internal interface between the GEMM driver (kernels/gemm/gemm.cpp) and its per-ISA microkernels
// (gemm_avx512.cpp, gemm_avx2.cpp, and the portable one in gemm.cpp).
//
// A microkernel computes one register tile C[mr x nr] over one K block. The driver calls it
// once per (tile, K block); the epilogue runs in the kernel's store so C is written once per
// K block.
#pragma once

#include <algorithm>
#include <cstdint>

#include <immintrin.h>

namespace exot {
namespace gemm_detail {

struct GemmTile {
    int64_t kc = 0;                 // K-block length (>= 1)
    // A read in place: element (r, k) of the tile is a[r * lda + k], or, when a_seg is set,
    // a[r * lda + a_seg[k / a_seg_len] + k % a_seg_len]: K is a run of segments of a_seg_len
    // contiguous values each at its own offset (a direct convolution reads one segment of
    // channels per kernel tap straight from the padded input; kc is a multiple of a_seg_len).
    const float* a = nullptr;
    int64_t lda = 0;
    const int64_t* a_seg = nullptr;
    int64_t a_seg_len = 0;
    // B panel slice: b[k * b_stride + j], b_stride = the panel width (a multiple of 16).
    const float* b = nullptr;
    int64_t b_stride = 0;
    float* c = nullptr;
    int64_t ldc = 0;
    int mr = 0, nr = 0;             // valid rows (<= kernel mr) and columns (<= b_stride)
    // v = alpha * acc (+ beta * C if load_c) (+ bias[j]) (then v * post_scale[j] + post_shift[j])
    // (+ residual[r * ldr + j]), relu, store. The multiply and the add of the affine step are
    // rounded on their own (a batch norm after the convolution, as PyTorch computes it).
    float alpha = 1.f;
    bool load_c = false;
    float beta = 0.f;
    const float* bias = nullptr;
    const float* post_scale = nullptr;   // both or neither; only on a sum's last K block
    const float* post_shift = nullptr;
    const float* residual = nullptr;
    int64_t ldr = 0;
    bool relu = false;
    // Every output's products summed strictly in k order, one FMA chain (GemmEpilogue::k_block
    // was given): a kernel may not split the chain for speed.
    bool in_order = false;
};

using GemmTileFn = void (*)(const GemmTile&);

struct GemmKernel {
    int mr;          // register-tile rows
    int min_panel;   // the B panel width it needs at least (it handles multiples of it)
    GemmTileFn run;
};

// Overrides the driver's blocking for measurements (negative values keep the current one;
// alias_bytes = 0 turns the copy of aliasing A strides off).
void set_gemm_blocking(int64_t kc, int64_t mc, int64_t nc, int64_t alias_bytes = -1);

GemmKernel gemm_kernel_avx512();   // 14 x 32, needs panels of 32
GemmKernel gemm_kernel_avx2();     // 6 x 16, any panel width that is a multiple of 16

// v * scale + shift with the product rounded before the add: the empty asm keeps a compiler
// building with -mfma from fusing the two.
inline float affine_rounded(float v, float scale, float shift) {
    float p = v * scale;
    __asm__("" : "+x"(p));
    return p + shift;
}

// The epilogue on an accumulator tile held in memory (edge tiles and the portable kernel).
// acc is [mr][acc_ld]; the tile covers t.mr x t.nr of C.
inline void store_tile_generic(const float* acc, int acc_ld, const GemmTile& t) {
    for (int r = 0; r < t.mr; ++r) {
        float* c = t.c + r * t.ldc;
        const float* res = t.residual ? t.residual + r * t.ldr : nullptr;
        for (int j = 0; j < t.nr; ++j) {
            float v = t.alpha * acc[r * acc_ld + j];
            if (t.load_c) v += t.beta * c[j];
            if (t.bias) v += t.bias[j];
            if (t.post_scale) v = affine_rounded(v, t.post_scale[j], t.post_shift[j]);
            if (res) v += res[j];
            if (t.relu) v = std::max(v, 0.f);
            c[j] = v;
        }
    }
}

}  // namespace gemm_detail
}  // namespace exot
