#include "kernels/gemm/gemm_portable_kernels.h"

#include <algorithm>

#include "kernels/gemm/gemm_bf16.h"
#include "kernels/gemm/gemm_store_generic.h"

namespace exot {
namespace gemm_detail {
namespace {

constexpr int kPortableMr = 4;

// fp32: 16-column slices, accumulators in a small array the compiler keeps in (SSE) registers.
void fp32_tile(const GemmTile& t) {
    GemmTile s = t;
    for (int j0 = 0; j0 < t.nr; j0 += 16) {
        float acc[kPortableMr][16] = {};
        const float* b = t.b + j0;
        for (int64_t k = 0; k < t.kc; ++k, b += t.b_stride) {
            const int64_t ak = t.a_seg ? t.a_seg[k / t.a_seg_len] + k % t.a_seg_len : k;
            for (int r = 0; r < t.mr; ++r) {
                const float av = t.a[r * t.lda + ak];
                for (int j = 0; j < 16; ++j) acc[r][j] += av * b[j];
            }
        }
        s.c = t.c + j0;
        s.nr = std::min(16, t.nr - j0);
        s.bias = t.bias ? t.bias + j0 : nullptr;
        s.post_scale = t.post_scale ? t.post_scale + j0 : nullptr;
        s.post_shift = t.post_shift ? t.post_shift + j0 : nullptr;
        s.residual = t.residual ? t.residual + j0 : nullptr;
        store_tile_generic(&acc[0][0], 16, s);
    }
}

inline float lo_half(uint32_t w) { return float_from_bf16(static_cast<uint16_t>(w & 0xFFFFu)); }
inline float hi_half(uint32_t w) { return float_from_bf16(static_cast<uint16_t>(w >> 16)); }

// bf16: the pair products of vdpbf16ps, each pair summed before it joins the accumulator.
void bf16_tile(const Bf16Tile& t) {
    constexpr int w = PackedBf16::kWidth;
    const Bf16Pair* a = t.a;
    float acc[kPortableMr][w] = {};
    for (int64_t p = 0; p < t.kc; ++p) {
        const uint32_t* b = t.b + p * w;
        const int64_t ap = t.a_seg ? t.a_seg[p / t.a_seg_len] / 2 + p % t.a_seg_len : p;
        for (int r = 0; r < t.mr; ++r) {
            const uint32_t av = a[r * t.lda + ap];   // may alias the bf16 elements
            const float a0 = lo_half(av), a1 = hi_half(av);
            for (int j = 0; j < w; ++j) acc[r][j] += a0 * lo_half(b[j]) + a1 * hi_half(b[j]);
        }
    }
    store_tile_generic(&acc[0][0], w, t);
}

// int8: the exact integer sums of vpdpbusd, then the dequantisation of gemm_tile.h's Int8Tile.
void int8_tile(const Int8Tile& t) {
    constexpr int kMaxWidth = 32;
    int32_t acc[kPortableMr][kMaxWidth] = {};
    for (int64_t q = 0; q < t.kc; ++q) {
        const uint32_t* b = t.b + q * t.b_stride;
        // Word q of the rows: in place, or in its segment (a direct convolution's taps).
        const U8Quad* a = t.a_seg ? t.a + t.a_seg[q / t.a_seg_len] / 4 + q % t.a_seg_len : t.a + q;
        for (int r = 0; r < t.mr; ++r) {
            const uint32_t av = a[r * t.lda];
            for (int j = 0; j < t.nr; ++j) {
                int32_t s = 0;
                for (int i = 0; i < 4; ++i)
                    s += static_cast<int32_t>((av >> (8 * i)) & 0xFFu) * static_cast<int8_t>(static_cast<uint8_t>(b[j] >> (8 * i)));
                acc[r][j] += s;
            }
        }
    }
    float v[kPortableMr][kMaxWidth] = {};
    for (int r = 0; r < t.mr; ++r)
        for (int j = 0; j < t.nr; ++j)
            v[r][j] = static_cast<float>(acc[r][j] - (t.b_sum ? t.a_zero[r] * t.b_sum[j] : 0)) * (t.a_scale[r] * t.b_scale[j]);
    store_tile_generic(&v[0][0], kMaxWidth, t);
}

}  // namespace

GemmKernel gemm_kernel_portable() { return GemmKernel{kPortableMr, 16, &fp32_tile}; }
Bf16Kernel gemm_bf16_kernel_portable() { return Bf16Kernel{kPortableMr, PackedBf16::kWidth, &bf16_tile}; }
Int8Kernel gemm_int8_kernel_portable() { return Int8Kernel{kPortableMr, 16, &int8_tile}; }

}  // namespace gemm_detail
}  // namespace exot
