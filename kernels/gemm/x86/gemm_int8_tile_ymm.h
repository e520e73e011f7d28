// The 256-bit int8 register tile shared by the AVX-VNNI and AVX2 microkernels: R x 16 int32 sums
// (2 ymm per row), the dequantising store and the fp32 epilogue. A kernel supplies its
// four-products-per-lane step as Ops::dot(acc, a_u8, b_s8), acc updated in place (vpdpbusd, or
// vpmaddubsw + vpmaddwd + vpaddd), and kMr. The steps end in inline asm that ties acc to one
// register: with the intrinsics alone GCC 12 copied every accumulator to a temporary and back
// and mirrored some to the stack on each k quad. Panels wider than 16 are run as 16-column slices.
// Internal linkage: included only by the translation units built with their ISA's flags.
#pragma once

#include <immintrin.h>

#include <cstdint>

#include "kernels/gemm/gemm_store_generic.h"
#include "kernels/gemm/gemm_tile.h"

namespace exot {
namespace gemm_detail {
namespace {

// acc holds the tile as [R][16] floats; full-width tiles take the vector path.
template <int R>
inline void epilogue_ymm(const float* acc, const Int8Tile& t) {
    if (t.nr < 16) {
        store_tile_generic(acc, 16, t);
        return;
    }
    const __m256 zero = _mm256_setzero_ps();
    __m256 bias0 = zero, bias1 = zero, sc0 = zero, sc1 = zero, sh0 = zero, sh1 = zero;
    if (t.bias) {
        bias0 = _mm256_loadu_ps(t.bias);
        bias1 = _mm256_loadu_ps(t.bias + 8);
    }
    if (t.post_scale) {
        sc0 = _mm256_loadu_ps(t.post_scale);
        sc1 = _mm256_loadu_ps(t.post_scale + 8);
        sh0 = _mm256_loadu_ps(t.post_shift);
        sh1 = _mm256_loadu_ps(t.post_shift + 8);
    }
    const __m256 alpha = _mm256_set1_ps(t.alpha), beta = _mm256_set1_ps(t.beta);
    for (int r = 0; r < R; ++r) {
        float* c = t.c + r * t.ldc;
        __m256 v0 = _mm256_load_ps(acc + r * 16);
        __m256 v1 = _mm256_load_ps(acc + r * 16 + 8);
        if (t.alpha != 1.f) {
            v0 = _mm256_mul_ps(alpha, v0);
            v1 = _mm256_mul_ps(alpha, v1);
        }
        if (t.load_c) {
            v0 = _mm256_fmadd_ps(beta, _mm256_loadu_ps(c), v0);
            v1 = _mm256_fmadd_ps(beta, _mm256_loadu_ps(c + 8), v1);
        }
        if (t.bias) {
            v0 = _mm256_add_ps(v0, bias0);
            v1 = _mm256_add_ps(v1, bias1);
        }
        if (t.post_scale) {
            v0 = _mm256_fmadd_ps(v0, sc0, sh0);
            v1 = _mm256_fmadd_ps(v1, sc1, sh1);
        }
        if (t.residual) {
            const float* res = t.residual + r * t.ldr;
            v0 = _mm256_add_ps(v0, _mm256_loadu_ps(res));
            v1 = _mm256_add_ps(v1, _mm256_loadu_ps(res + 8));
        }
        if (t.relu) {
            v0 = _mm256_max_ps(v0, zero);
            v1 = _mm256_max_ps(v1, zero);
        }
        _mm256_storeu_ps(c, v0);
        _mm256_storeu_ps(c + 8, v1);
    }
}

// One 16-column slice (t.nr <= 16; b_scale and b_sum are padded to whole panels).
template <typename Ops, int R>
void tile16(const Int8Tile& t) {
    __m256i c0[R], c1[R];
#pragma GCC unroll 6
    for (int r = 0; r < R; ++r) c0[r] = c1[r] = _mm256_setzero_si256();
    const int64_t lda = t.lda, bs = t.b_stride;
    const uint32_t* b = t.b;
    // All of K from t.a, or segment by segment (a direct convolution's taps, GemmTileOf::a_seg).
    const int64_t segs = t.a_seg ? t.kc / t.a_seg_len : 1, seg_len = t.a_seg ? t.a_seg_len : t.kc;
    for (int64_t s = 0; s < segs; ++s) {
        const U8Quad* a = t.a_seg ? t.a + t.a_seg[s] / 4 : t.a;
        for (int64_t q = 0; q < seg_len; ++q) {
            const __m256i b0 = _mm256_load_si256(reinterpret_cast<const __m256i*>(b));
            const __m256i b1 = _mm256_load_si256(reinterpret_cast<const __m256i*>(b + 8));
#pragma GCC unroll 6
            for (int r = 0; r < R; ++r) {
                const __m256i av = _mm256_set1_epi32(static_cast<int>(a[r * lda]));
                Ops::dot(c0[r], av, b0);
                Ops::dot(c1[r], av, b1);
            }
            a += 1;
            b += bs;
        }
    }
    const __m256i zero = _mm256_setzero_si256();
    const __m256i sum0 = t.b_sum ? _mm256_loadu_si256(reinterpret_cast<const __m256i*>(t.b_sum)) : zero;
    const __m256i sum1 = t.b_sum ? _mm256_loadu_si256(reinterpret_cast<const __m256i*>(t.b_sum + 8)) : zero;
    const __m256 sb0 = _mm256_loadu_ps(t.b_scale), sb1 = _mm256_loadu_ps(t.b_scale + 8);
    alignas(32) float acc[R * 16];
#pragma GCC unroll 6
    for (int r = 0; r < R; ++r) {
        const __m256 sa = _mm256_set1_ps(t.a_scale[r]);
        const __m256i zp = _mm256_set1_epi32(t.b_sum ? t.a_zero[r] : 0);
        const __m256i comp0 = _mm256_mullo_epi32(zp, sum0), comp1 = _mm256_mullo_epi32(zp, sum1);
        _mm256_store_ps(acc + r * 16, _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_sub_epi32(c0[r], comp0)), _mm256_mul_ps(sa, sb0)));
        _mm256_store_ps(acc + r * 16 + 8,
                        _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_sub_epi32(c1[r], comp1)), _mm256_mul_ps(sa, sb1)));
    }
    epilogue_ymm<R>(acc, t);
}

template <typename Ops, int R>
void tile(const Int8Tile& t) {
    Int8Tile s = t;
    for (int j0 = 0; j0 < t.nr; j0 += 16) {
        s.b = t.b + j0;
        s.c = t.c + j0;
        s.nr = t.nr - j0 < 16 ? t.nr - j0 : 16;
        s.bias = t.bias ? t.bias + j0 : nullptr;
        s.post_scale = t.post_scale ? t.post_scale + j0 : nullptr;
        s.post_shift = t.post_shift ? t.post_shift + j0 : nullptr;
        s.residual = t.residual ? t.residual + j0 : nullptr;
        s.b_scale = t.b_scale + j0;
        s.b_sum = t.b_sum ? t.b_sum + j0 : nullptr;
        tile16<Ops, R>(s);
    }
}

template <typename Ops>
void run_tile(const Int8Tile& t) {
    switch (t.mr) {
        case 1: tile<Ops, 1>(t); break;
        case 2: tile<Ops, 2>(t); break;
        case 3: tile<Ops, 3>(t); break;
        case 4: tile<Ops, 4>(t); break;
        case 5: if constexpr (Ops::kMr >= 5) tile<Ops, 5>(t); break;
        case 6: if constexpr (Ops::kMr >= 6) tile<Ops, 6>(t); break;
        default: break;
    }
}

}  // namespace
}  // namespace gemm_detail
}  // namespace exot
