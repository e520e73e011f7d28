// AVX512_BF16 GEMM microkernel: a 14 x 32 register tile (28 zmm accumulators, 2 for the B
// pairs, 1 for the broadcast A pair). Per k pair: 2 aligned B loads, 14 broadcasts, 28
// vdpbf16ps (two multiply-adds per lane each). Also the fp32 -> bf16 row conversion.
// GCC 12 reports its own _mm512_undefined_ps() inside the intrinsics as uninitialised.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"

#include <immintrin.h>

#include "kernels/gemm/x86/gemm_bf16_x86.h"

namespace exot {
namespace gemm_bf16_detail {
namespace {

constexpr int kMr = 14;
constexpr int kPanel = 32;

inline __m512bh as_bh(__m512i v) { return (__m512bh)v; }   // same 64 bytes, other element type

// The block's share of the epilogue on the accumulators of R rows (see gemm_bf16_x86.h).
template <int R>
inline void store(__m512 (&c0)[R], __m512 (&c1)[R], const Bf16Tile& t) {
    const __mmask16 m0 = t.nr >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << t.nr) - 1u);
    const __mmask16 m1 = t.nr >= 32 ? __mmask16(0xFFFF)
                                    : (t.nr <= 16 ? __mmask16(0) : __mmask16((1u << (t.nr - 16)) - 1u));
    const __m512 zero = _mm512_setzero_ps();
    __m512 bias0 = zero, bias1 = zero, sc0 = zero, sc1 = zero, sh0 = zero, sh1 = zero;
    if (t.first && t.bias) {
        bias0 = _mm512_maskz_loadu_ps(m0, t.bias);
        bias1 = _mm512_maskz_loadu_ps(m1, t.bias + 16);
    }
    const bool post = t.last && t.post_scale;
    if (post) {
        sc0 = _mm512_maskz_loadu_ps(m0, t.post_scale);
        sc1 = _mm512_maskz_loadu_ps(m1, t.post_scale + 16);
        sh0 = _mm512_maskz_loadu_ps(m0, t.post_shift);
        sh1 = _mm512_maskz_loadu_ps(m1, t.post_shift + 16);
    }
#pragma GCC unroll 14
    for (int r = 0; r < R; ++r) {
        float* c = t.c + r * t.ldc;
        __m512 v0 = c0[r], v1 = c1[r];
        if (t.first) {
            if (t.bias) {
                v0 = _mm512_add_ps(v0, bias0);
                v1 = _mm512_add_ps(v1, bias1);
            }
            if (t.residual_first) {
                const float* res = t.residual_first + r * t.ldr;
                v0 = _mm512_add_ps(v0, _mm512_maskz_loadu_ps(m0, res));
                v1 = _mm512_add_ps(v1, _mm512_maskz_loadu_ps(m1, res + 16));
            }
        } else {
            v0 = _mm512_add_ps(v0, _mm512_maskz_loadu_ps(m0, c));
            v1 = _mm512_add_ps(v1, _mm512_maskz_loadu_ps(m1, c + 16));
        }
        if (t.last) {
            if (post) {
                v0 = _mm512_fmadd_ps(v0, sc0, sh0);
                v1 = _mm512_fmadd_ps(v1, sc1, sh1);
            }
            if (t.residual_last) {
                const float* res = t.residual_last + r * t.ldr;
                v0 = _mm512_add_ps(v0, _mm512_maskz_loadu_ps(m0, res));
                v1 = _mm512_add_ps(v1, _mm512_maskz_loadu_ps(m1, res + 16));
            }
            if (t.relu) {
                v0 = _mm512_max_ps(v0, zero);
                v1 = _mm512_max_ps(v1, zero);
            }
        }
        _mm512_mask_storeu_ps(c, m0, v0);
        _mm512_mask_storeu_ps(c + 16, m1, v1);
    }
}

// Row r of the tile from four base pointers (rows 0, 4, 7, 11) and the strides l and 3l, so
// every broadcast is one addressing mode (base + index * scale) and the 14 row addresses need
// 6 registers instead of 14 (which spilled to the stack).
inline const Bf16Pair* row_ptr(int r, const Bf16Pair* a0, const Bf16Pair* a4, const Bf16Pair* a7,
                               const Bf16Pair* a11, int64_t l, int64_t l3) {
    switch (r) {
        case 0: return a0;
        case 1: return a0 + l;
        case 2: return a0 + 2 * l;
        case 3: return a0 + l3;
        case 4: return a4;
        case 5: return a4 + l;
        case 6: return a4 + 2 * l;
        case 7: return a7;
        case 8: return a7 + l;
        case 9: return a7 + 2 * l;
        case 10: return a7 + l3;
        case 11: return a11;
        case 12: return a11 + l;
        default: return a11 + 2 * l;
    }
}

// n k pairs from the rows at a (stride l words) against b, into the accumulators.
template <int R>
inline void accumulate(const Bf16Pair* a, int64_t l, const uint32_t*& b, int64_t n, __m512 (&c0)[R], __m512 (&c1)[R]) {
    const int64_t l3 = 3 * l;
    // Bases of rows past R are never read (row_ptr folds away for them).
    const Bf16Pair* a0 = a;
    const Bf16Pair* a4 = a + (R > 4 ? 4 * l : 0);
    const Bf16Pair* a7 = a + (R > 7 ? 7 * l : 0);
    const Bf16Pair* a11 = a + (R > 11 ? 11 * l : 0);
    for (int64_t p = 0; p < n; ++p) {
        const __m512bh b0 = as_bh(_mm512_load_si512(b));
        const __m512bh b1 = as_bh(_mm512_load_si512(b + 16));
#pragma GCC unroll 14
        for (int r = 0; r < R; ++r) {
            const __m512bh av = as_bh(_mm512_set1_epi32(static_cast<int>(*row_ptr(r, a0, a4, a7, a11, l, l3))));
            c0[r] = _mm512_dpbf16_ps(c0[r], av, b0);
            c1[r] = _mm512_dpbf16_ps(c1[r], av, b1);
        }
        ++a0;
        ++a4;
        ++a7;
        ++a11;
        b += kPanel;
    }
}

template <int R>
void tile(const Bf16Tile& t) {
    __m512 c0[R], c1[R];
#pragma GCC unroll 14
    for (int r = 0; r < R; ++r) c0[r] = c1[r] = _mm512_setzero_ps();
    const uint32_t* b = t.b;
    if (!t.a_seg) {
        accumulate<R>(t.a, t.lda, b, t.kp, c0, c1);
    } else {
        for (int64_t s = 0, n = t.kp / t.a_seg_pairs; s < n; ++s)
            accumulate<R>(t.a + t.a_seg[s] / 2, t.lda, b, t.a_seg_pairs, c0, c1);
    }
    store<R>(c0, c1, t);
}

// Tiles of 1-3 rows (the decoder's single query, the OOD head's MLP) have too few accumulator
// chains to hide the instruction's latency: U independent sets over consecutive k pairs.
template <int R, int U>
void tile_short(const Bf16Tile& t) {
    __m512 c0[U][R], c1[U][R];
#pragma GCC unroll 8
    for (int u = 0; u < U; ++u)
#pragma GCC unroll 3
        for (int r = 0; r < R; ++r) c0[u][r] = c1[u][r] = _mm512_setzero_ps();
    const Bf16Pair* a = t.a;
    const int64_t lda = t.lda;
    const uint32_t* b = t.b;
    int64_t p = 0;
    for (; p + U <= t.kp; p += U) {
#pragma GCC unroll 8
        for (int u = 0; u < U; ++u) {
            const __m512bh b0 = as_bh(_mm512_load_si512(b + u * kPanel));
            const __m512bh b1 = as_bh(_mm512_load_si512(b + u * kPanel + 16));
#pragma GCC unroll 3
            for (int r = 0; r < R; ++r) {
                const __m512bh av = as_bh(_mm512_set1_epi32(static_cast<int>(a[r * lda + u])));
                c0[u][r] = _mm512_dpbf16_ps(c0[u][r], av, b0);
                c1[u][r] = _mm512_dpbf16_ps(c1[u][r], av, b1);
            }
        }
        a += U;
        b += U * kPanel;
    }
    for (; p < t.kp; ++p) {
        const __m512bh b0 = as_bh(_mm512_load_si512(b));
        const __m512bh b1 = as_bh(_mm512_load_si512(b + 16));
#pragma GCC unroll 3
        for (int r = 0; r < R; ++r) {
            const __m512bh av = as_bh(_mm512_set1_epi32(static_cast<int>(a[r * lda])));
            c0[0][r] = _mm512_dpbf16_ps(c0[0][r], av, b0);
            c1[0][r] = _mm512_dpbf16_ps(c1[0][r], av, b1);
        }
        a += 1;
        b += kPanel;
    }
#pragma GCC unroll 8
    for (int u = 1; u < U; ++u)
#pragma GCC unroll 3
        for (int r = 0; r < R; ++r) {
            c0[0][r] = _mm512_add_ps(c0[0][r], c0[u][r]);
            c1[0][r] = _mm512_add_ps(c1[0][r], c1[u][r]);
        }
    store<R>(c0[0], c1[0], t);
}

void run_tile(const Bf16Tile& t) {
    // Segmented A (direct convolutions): one chain per output even in short tiles, which are
    // only the narrow edges of tiny maps there.
    switch (t.mr) {
        case 1: t.a_seg ? tile<1>(t) : tile_short<1, 8>(t); break;
        case 2: t.a_seg ? tile<2>(t) : tile_short<2, 4>(t); break;
        case 3: t.a_seg ? tile<3>(t) : tile_short<3, 2>(t); break;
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

Bf16Kernel gemm_bf16_kernel_avx512() { return Bf16Kernel{kMr, &run_tile}; }

void bf16_convert_rows_avx512(const float* src, int64_t lds, int64_t rows, int64_t K, uint16_t* dst, int64_t ldd) {
    const int64_t padded = (K + 1) / 2 * 2;
    for (int64_t r = 0; r < rows; ++r) {
        const float* s = src + r * lds;
        uint16_t* d = dst + r * ldd;
        int64_t k = 0;
        for (; k + 32 <= K; k += 32) {
            const __m512bh v = _mm512_cvtne2ps_pbh(_mm512_loadu_ps(s + k + 16), _mm512_loadu_ps(s + k));
            _mm512_storeu_si512(d + k, (__m512i)v);
        }
        if (k < padded) {
            // Lanes past K load as zero, which also writes the padding column of an odd K.
            const int64_t left = K - k;
            const __mmask16 lo = left >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << left) - 1u);
            const __mmask16 hi = left <= 16 ? __mmask16(0) : __mmask16((1u << (left - 16)) - 1u);
            const __m512bh v = _mm512_cvtne2ps_pbh(_mm512_maskz_loadu_ps(hi, s + k + 16), _mm512_maskz_loadu_ps(lo, s + k));
            const int64_t out = padded - k;
            const __mmask32 m = out >= 32 ? __mmask32(0xFFFFFFFFu) : __mmask32((1u << out) - 1u);
            _mm512_mask_storeu_epi16(d + k, m, (__m512i)v);
        }
    }
}

}  // namespace gemm_bf16_detail
}  // namespace exot
