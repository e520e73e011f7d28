// The 14 x 32 AVX-512 register tile shared by the fp32 and bf16 microkernels (28 zmm
// accumulators, 2 for the B words, 1 for the broadcast A word): the epilogue, the tile over
// whole K blocks, the short tiles with split chains, and the dispatch on the row count. A
// kernel supplies its multiply-add as Ops:
//   Tile, AWord, BVec    the tile type (gemm_tile.h), its A word, a register of 16 B words
//   kKPerWord            k per word (a_seg offsets are in A elements)
//   kFusedAffine         post_scale/post_shift as one FMA (bf16) or rounded twice (fp32)
//   kShortChains1..3     independent accumulator sets of the 1-3 row tiles
//   load_b(b), broadcast(a), madd(acc, av, bv), accumulate<R>(a, lda, b, n, c0, c1)
// Internal linkage: included only by the -mavx512 translation units, each with its own copy.
#pragma once

#include <immintrin.h>

#include <cstdint>

#include "kernels/gemm/gemm_tile.h"

namespace exot {
namespace gemm_detail {
namespace {

constexpr int kMr = 14;
constexpr int kPanel = 32;

// The block's epilogue on an accumulator tile held as [R][32]; columns past t.nr are masked off.
template <int R, bool kFusedAffine, typename Tile>
inline void epilogue(const float* acc, const Tile& t) {
    const __mmask16 m0 = t.nr >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << t.nr) - 1u);
    const __mmask16 m1 = t.nr >= 32 ? __mmask16(0xFFFF)
                                    : (t.nr <= 16 ? __mmask16(0) : __mmask16((1u << (t.nr - 16)) - 1u));
    const __m512 alpha = _mm512_set1_ps(t.alpha);
    const __m512 beta = _mm512_set1_ps(t.beta);
    const __m512 zero = _mm512_setzero_ps();
    __m512 bias0 = zero, bias1 = zero, sc0 = zero, sc1 = zero, sh0 = zero, sh1 = zero;
    if (t.bias) {
        bias0 = _mm512_maskz_loadu_ps(m0, t.bias);
        bias1 = _mm512_maskz_loadu_ps(m1, t.bias + 16);
    }
    if (t.post_scale) {
        sc0 = _mm512_maskz_loadu_ps(m0, t.post_scale);
        sc1 = _mm512_maskz_loadu_ps(m1, t.post_scale + 16);
        sh0 = _mm512_maskz_loadu_ps(m0, t.post_shift);
        sh1 = _mm512_maskz_loadu_ps(m1, t.post_shift + 16);
    }
    for (int r = 0; r < R; ++r) {
        float* c = t.c + r * t.ldc;
        __m512 v0 = _mm512_load_ps(acc + r * 32);
        __m512 v1 = _mm512_load_ps(acc + r * 32 + 16);
        if (t.alpha != 1.f) {
            v0 = _mm512_mul_ps(alpha, v0);
            v1 = _mm512_mul_ps(alpha, v1);
        }
        if (t.load_c) {
            v0 = _mm512_fmadd_ps(beta, _mm512_maskz_loadu_ps(m0, c), v0);
            v1 = _mm512_fmadd_ps(beta, _mm512_maskz_loadu_ps(m1, c + 16), v1);
        }
        if (t.bias) {
            v0 = _mm512_add_ps(v0, bias0);
            v1 = _mm512_add_ps(v1, bias1);
        }
        if (t.post_scale) {
            if (kFusedAffine) {
                v0 = _mm512_fmadd_ps(v0, sc0, sh0);
                v1 = _mm512_fmadd_ps(v1, sc1, sh1);
            } else {
                v0 = _mm512_mul_ps(v0, sc0);
                v1 = _mm512_mul_ps(v1, sc1);
                __asm__("" : "+v"(v0), "+v"(v1));   // no fused multiply-add across this point
                v0 = _mm512_add_ps(v0, sh0);
                v1 = _mm512_add_ps(v1, sh1);
            }
        }
        if (t.residual) {
            const float* res = t.residual + r * t.ldr;
            v0 = _mm512_add_ps(v0, _mm512_maskz_loadu_ps(m0, res));
            v1 = _mm512_add_ps(v1, _mm512_maskz_loadu_ps(m1, res + 16));
        }
        if (t.relu) {
            v0 = _mm512_max_ps(v0, zero);
            v1 = _mm512_max_ps(v1, zero);
        }
        _mm512_mask_storeu_ps(c, m0, v0);
        _mm512_mask_storeu_ps(c + 16, m1, v1);
    }
}

// Accumulators to memory once per tile (fully unrolled, so they stay in registers before).
template <int R, bool kFusedAffine, typename Tile>
inline void finish(__m512 (&c0)[R], __m512 (&c1)[R], const Tile& t) {
    alignas(64) float acc[R * 32];
#pragma GCC unroll 14
    for (int r = 0; r < R; ++r) {
        _mm512_store_ps(acc + r * 32, c0[r]);
        _mm512_store_ps(acc + r * 32 + 16, c1[r]);
    }
    epilogue<R, kFusedAffine>(acc, t);
}

// A read in place: word (r, k) at a[r * lda + k], or segment by segment (GemmTileOf::a_seg).
template <typename Ops, int R>
void tile(const typename Ops::Tile& t) {
    __m512 c0[R], c1[R];
#pragma GCC unroll 14
    for (int r = 0; r < R; ++r) c0[r] = c1[r] = _mm512_setzero_ps();
    const auto* b = t.b;
    const typename Ops::AWord* a = t.a;
    if (!t.a_seg) {
        Ops::template accumulate<R>(a, t.lda, b, t.kc, c0, c1);
    } else {
        for (int64_t s = 0, n = t.kc / t.a_seg_len; s < n; ++s)
            Ops::template accumulate<R>(a + t.a_seg[s] / Ops::kKPerWord, t.lda, b, t.a_seg_len, c0, c1);
    }
    finish<R, Ops::kFusedAffine>(c0, c1, t);
}

// Tiles of 1-3 rows (the decoder's single query, the OOD head's MLP) have only 2-6
// accumulator chains, too few to cover the multiply-add latency; they keep U independent sets
// over consecutive k words and add them up at the end.
template <typename Ops, int R, int U>
void tile_short(const typename Ops::Tile& t) {
    __m512 c0[U][R], c1[U][R];
#pragma GCC unroll 16
    for (int u = 0; u < U; ++u)
#pragma GCC unroll 3
        for (int r = 0; r < R; ++r) c0[u][r] = c1[u][r] = _mm512_setzero_ps();
    const typename Ops::AWord* a = t.a;
    const int64_t lda = t.lda;
    const auto* b = t.b;
    int64_t k = 0;
    for (; k + U <= t.kc; k += U) {
#pragma GCC unroll 16
        for (int u = 0; u < U; ++u) {
            const typename Ops::BVec b0 = Ops::load_b(b + u * kPanel);
            const typename Ops::BVec b1 = Ops::load_b(b + u * kPanel + 16);
#pragma GCC unroll 3
            for (int r = 0; r < R; ++r) {
                const auto av = Ops::broadcast(a + r * lda + u);
                c0[u][r] = Ops::madd(c0[u][r], av, b0);
                c1[u][r] = Ops::madd(c1[u][r], av, b1);
            }
        }
        a += U;
        b += U * kPanel;
    }
    for (; k < t.kc; ++k) {
        const typename Ops::BVec b0 = Ops::load_b(b);
        const typename Ops::BVec b1 = Ops::load_b(b + 16);
#pragma GCC unroll 3
        for (int r = 0; r < R; ++r) {
            const auto av = Ops::broadcast(a + r * lda);
            c0[0][r] = Ops::madd(c0[0][r], av, b0);
            c1[0][r] = Ops::madd(c1[0][r], av, b1);
        }
        a += 1;
        b += kPanel;
    }
#pragma GCC unroll 16
    for (int u = 1; u < U; ++u)
#pragma GCC unroll 3
        for (int r = 0; r < R; ++r) {
            c0[0][r] = _mm512_add_ps(c0[0][r], c0[u][r]);
            c1[0][r] = _mm512_add_ps(c1[0][r], c1[u][r]);
        }
    finish<R, Ops::kFusedAffine>(c0[0], c1[0], t);
}

template <typename Ops>
void run_tile(const typename Ops::Tile& t) {
    // Segmented A (direct convolutions) keeps one chain even in short tiles: those are only
    // the narrow edges of tiny feature maps there.
    const bool one_chain = t.in_order || t.a_seg;
    switch (t.mr) {
        case 1: one_chain ? tile<Ops, 1>(t) : tile_short<Ops, 1, Ops::kShortChains1>(t); break;
        case 2: one_chain ? tile<Ops, 2>(t) : tile_short<Ops, 2, Ops::kShortChains2>(t); break;
        case 3: one_chain ? tile<Ops, 3>(t) : tile_short<Ops, 3, Ops::kShortChains3>(t); break;
        case 4: tile<Ops, 4>(t); break;
        case 5: tile<Ops, 5>(t); break;
        case 6: tile<Ops, 6>(t); break;
        case 7: tile<Ops, 7>(t); break;
        case 8: tile<Ops, 8>(t); break;
        case 9: tile<Ops, 9>(t); break;
        case 10: tile<Ops, 10>(t); break;
        case 11: tile<Ops, 11>(t); break;
        case 12: tile<Ops, 12>(t); break;
        case 13: tile<Ops, 13>(t); break;
        case 14: tile<Ops, 14>(t); break;
        default: break;
    }
}

}  // namespace
}  // namespace gemm_detail
}  // namespace exot
