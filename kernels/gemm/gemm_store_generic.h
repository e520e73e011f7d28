// The tile epilogue (gemm_tile.h) on accumulators held in memory, in plain C++: the portable
// kernels' store and the AVX2 kernel's edge tiles.
#pragma once

#include <algorithm>
#include <cstdint>

#include "kernels/gemm/gemm_tile.h"

namespace exot {
namespace gemm_detail {
// Internal linkage: this header is included by translation units built for different ISAs,
// and one shared inline copy could be the AVX2 build running on a baseline CPU.
namespace {

// v * scale + shift with the product rounded before the add: the empty asm keeps a compiler
// building with -mfma from fusing the two.
inline float affine_rounded(float v, float scale, float shift) {
    float p = v * scale;
    __asm__("" : "+x"(p));
    return p + shift;
}

// acc is [mr][acc_ld]; the tile covers t.mr x t.nr of C.
template <typename Tile>
void store_tile_generic(const float* acc, int acc_ld, const Tile& t) {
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

}  // namespace
}  // namespace gemm_detail
}  // namespace exot
