// AVX-512 GEMM microkernel: a 14 x 32 register tile (28 zmm accumulators, 2 for the B row,
// 1 for the broadcast A value). Per k step: 2 aligned B loads, 14 broadcasts, 28 FMAs.
// GCC 12 reports its own _mm512_undefined_ps() inside the intrinsics as uninitialised.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"

#include <immintrin.h>

#include "kernels/gemm/x86/gemm_x86.h"

namespace exot {
namespace gemm_detail {
namespace {

constexpr int kMr = 14;
constexpr int kPanel = 32;

// acc holds the tile as [R][32]; columns past t.nr are masked off.
template <int R>
inline void epilogue(const float* acc, const GemmTile& t) {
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
            v0 = _mm512_mul_ps(v0, sc0);
            v1 = _mm512_mul_ps(v1, sc1);
            __asm__("" : "+v"(v0), "+v"(v1));   // no fused multiply-add across this point
            v0 = _mm512_add_ps(v0, sh0);
            v1 = _mm512_add_ps(v1, sh1);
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
template <int R>
inline void finish(__m512 (&c0)[R], __m512 (&c1)[R], const GemmTile& t) {
    alignas(64) float acc[R * 32];
#pragma GCC unroll 14
    for (int r = 0; r < R; ++r) {
        _mm512_store_ps(acc + r * 32, c0[r]);
        _mm512_store_ps(acc + r * 32 + 16, c1[r]);
    }
    epilogue<R>(acc, t);
}

// n steps of k from a (broadcasts straight from the rows of A) and b, one FMA chain per output.
template <int R>
inline void accumulate(const float* a, int64_t lda, const float*& b, int64_t n, __m512 (&c0)[R], __m512 (&c1)[R]) {
    for (int64_t k = 0; k < n; ++k) {
        const __m512 b0 = _mm512_load_ps(b);
        const __m512 b1 = _mm512_load_ps(b + 16);
#pragma GCC unroll 14
        for (int r = 0; r < R; ++r) {
            const __m512 av = _mm512_set1_ps(a[r * lda]);
            c0[r] = _mm512_fmadd_ps(av, b0, c0[r]);
            c1[r] = _mm512_fmadd_ps(av, b1, c1[r]);
        }
        a += 1;
        b += kPanel;
    }
}

// A read in place: a[r * lda + k], or segment by segment (GemmTile::a_seg).
template <int R>
void tile(const GemmTile& t) {
    __m512 c0[R], c1[R];
#pragma GCC unroll 14
    for (int r = 0; r < R; ++r) c0[r] = c1[r] = _mm512_setzero_ps();
    const float* b = t.b;
    if (!t.a_seg) {
        accumulate<R>(t.a, t.lda, b, t.kc, c0, c1);
    } else {
        for (int64_t s = 0, n = t.kc / t.a_seg_len; s < n; ++s)
            accumulate<R>(t.a + t.a_seg[s], t.lda, b, t.a_seg_len, c0, c1);
    }
    finish<R>(c0, c1, t);
}

// Tiles of 1-3 rows have only 2-6 accumulator chains, too few to cover the FMA latency
// (4 cycles x 2 pipes); they keep U independent sets over consecutive k and add them up at the
// end. This is the GEMV shape of the decoder's single query.
template <int R, int U>
void tile_short(const GemmTile& t) {
    __m512 c0[U][R], c1[U][R];
#pragma GCC unroll 16
    for (int u = 0; u < U; ++u)
#pragma GCC unroll 3
        for (int r = 0; r < R; ++r) c0[u][r] = c1[u][r] = _mm512_setzero_ps();
    const float* a = t.a;
    const int64_t lda = t.lda;
    const float* b = t.b;
    int64_t k = 0;
    for (; k + U <= t.kc; k += U) {
#pragma GCC unroll 16
        for (int u = 0; u < U; ++u) {
            const __m512 b0 = _mm512_load_ps(b + u * kPanel);
            const __m512 b1 = _mm512_load_ps(b + u * kPanel + 16);
#pragma GCC unroll 3
            for (int r = 0; r < R; ++r) {
                const __m512 av = _mm512_set1_ps(a[r * lda + u]);
                c0[u][r] = _mm512_fmadd_ps(av, b0, c0[u][r]);
                c1[u][r] = _mm512_fmadd_ps(av, b1, c1[u][r]);
            }
        }
        a += U;
        b += U * kPanel;
    }
    for (; k < t.kc; ++k) {
        const __m512 b0 = _mm512_load_ps(b);
        const __m512 b1 = _mm512_load_ps(b + 16);
#pragma GCC unroll 3
        for (int r = 0; r < R; ++r) {
            const __m512 av = _mm512_set1_ps(a[r * lda]);
            c0[0][r] = _mm512_fmadd_ps(av, b0, c0[0][r]);
            c1[0][r] = _mm512_fmadd_ps(av, b1, c1[0][r]);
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
    finish<R>(c0[0], c1[0], t);
}

void run_tile(const GemmTile& t) {
    // Segmented A (direct convolutions) keeps one chain even in short tiles: those are only
    // the narrow edges of tiny feature maps there.
    const bool one_chain = t.in_order || t.a_seg;
    switch (t.mr) {
        case 1: one_chain ? tile<1>(t) : tile_short<1, 4>(t); break;
        case 2: one_chain ? tile<2>(t) : tile_short<2, 2>(t); break;
        case 3: one_chain ? tile<3>(t) : tile_short<3, 2>(t); break;
        case 4: tile<4>(t); break;
        case 5: tile<5>(t); break;
        case 6: tile<6>(t); break;
        case 7: tile<7>(t); break;
        case 8: tile<8>(t); break;
        case 9: tile<9>(t); break;
        case 10: tile<10>(t); break;
        case 11: tile<11>(t); break;
        case 12: tile<12>(t); break;
        case 13: tile<13>(t); break;
        case 14: tile<14>(t); break;
        default: break;
    }
}

}  // namespace

GemmKernel gemm_kernel_avx512() { return GemmKernel{kMr, kPanel, &run_tile}; }

}  // namespace gemm_detail
}  // namespace exot
