// AVX512_VNNI int8 GEMM microkernel: a 14 x 32 tile of int32 sums (28 zmm accumulators, 2 for
// the B words, 1 for the broadcast A word). Per k quad: 2 aligned B loads, 14 broadcasts, 28
// vpdpbusd (four multiply-adds per lane each). The store dequantises (Int8Tile, gemm_tile.h)
// and then runs the fp32 tile's epilogue (gemm_tile_avx512.h).
// GCC 12 reports its own _mm512_undefined_ps() inside the intrinsics as uninitialised.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"

#include <immintrin.h>

#include <cmath>
#include <cstring>

#include "kernels/gemm/x86/gemm_tile_avx512.h"
#include "kernels/gemm/x86/gemm_x86.h"

namespace exot {
namespace gemm_detail {
namespace {


// Row r from four bases (rows 0, 4, 7, 11) and the strides l and 3l: every broadcast is one
// addressing mode, and the 14 row addresses need 6 registers instead of 14 (which spilled).
inline const U8Quad* row_ptr(int r, const U8Quad* a0, const U8Quad* a4, const U8Quad* a7, const U8Quad* a11,
                             int64_t l, int64_t l3) {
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

inline __m512i bcast(const U8Quad* p) { return _mm512_set1_epi32(static_cast<int>(*p)); }

// acc += the u8 x s8 quad products of a and b, in place. Through the intrinsic, GCC 12 copied
// every accumulator to a temporary and back, and mirrored it to the stack, inside the k loop
// (measured: the kernel at about a third of the vpdpbusd peak, its time on those copies). The
// asm ties the accumulator to one register: the k loop is 2 loads, 14 broadcasts and 28
// vpdpbusd, nothing else.
inline void dpbusd(__m512i& acc, __m512i a, __m512i b) { __asm__("vpdpbusd %2, %1, %0" : "+v"(acc) : "v"(a), "v"(b)); }

// The int32 sums to floats: (acc - a_zero[r] * b_sum) * (a_scale[r] * b_scale), then the fp32
// epilogue.
template <int R>
inline void finish(__m512i (&c0)[R], __m512i (&c1)[R], const Int8Tile& t) {
    const __m512i sum0 = t.b_sum ? _mm512_loadu_si512(t.b_sum) : _mm512_setzero_si512();
    const __m512i sum1 = t.b_sum ? _mm512_loadu_si512(t.b_sum + 16) : _mm512_setzero_si512();
    const __m512 sb0 = _mm512_loadu_ps(t.b_scale), sb1 = _mm512_loadu_ps(t.b_scale + 16);
    alignas(64) float acc[R * 32];
#pragma GCC unroll 14
    for (int r = 0; r < R; ++r) {
        const __m512 sa = _mm512_set1_ps(t.a_scale[r]);
        const __m512i zp = _mm512_set1_epi32(t.b_sum ? t.a_zero[r] : 0);
        const __m512i comp0 = _mm512_mullo_epi32(zp, sum0), comp1 = _mm512_mullo_epi32(zp, sum1);
        _mm512_store_ps(acc + r * 32, _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_sub_epi32(c0[r], comp0)), _mm512_mul_ps(sa, sb0)));
        _mm512_store_ps(acc + r * 32 + 16,
                        _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_sub_epi32(c1[r], comp1)), _mm512_mul_ps(sa, sb1)));
    }
    epilogue<R, true>(acc, t);
}

template <int R>
void tile(const Int8Tile& t) {
    __m512i c0[R], c1[R];
#pragma GCC unroll 14
    for (int r = 0; r < R; ++r) c0[r] = c1[r] = _mm512_setzero_si512();
    const int64_t l = t.lda, l3 = 3 * l;
    const uint32_t* b = t.b;
    // All of K from t.a, or segment by segment (a direct convolution's taps, GemmTileOf::a_seg).
    const int64_t segs = t.a_seg ? t.kc / t.a_seg_len : 1, seg_len = t.a_seg ? t.a_seg_len : t.kc;
    for (int64_t s = 0; s < segs; ++s) {
        const U8Quad* a0 = t.a_seg ? t.a + t.a_seg[s] / 4 : t.a;
        const U8Quad* a4 = a0 + (R > 4 ? 4 * l : 0);
        const U8Quad* a7 = a0 + (R > 7 ? 7 * l : 0);
        const U8Quad* a11 = a0 + (R > 11 ? 11 * l : 0);
        for (int64_t q = 0; q < seg_len; ++q) {
            const __m512i b0 = _mm512_load_si512(b);
            const __m512i b1 = _mm512_load_si512(b + 16);
#pragma GCC unroll 14
            for (int r = 0; r < R; ++r) {
                const __m512i av = bcast(row_ptr(r, a0, a4, a7, a11, l, l3));
                dpbusd(c0[r], av, b0);
                dpbusd(c1[r], av, b1);
            }
            ++a0;
            ++a4;
            ++a7;
            ++a11;
            b += kPanel;
        }
    }
    finish<R>(c0, c1, t);
}

// 1-3 rows (the decoder's query, the OOD head's MLP): U independent accumulator sets over
// consecutive k quads hide vpdpbusd's latency; integer sums, so the split changes nothing.
template <int R, int U>
void tile_short(const Int8Tile& t) {
    __m512i c0[U][R], c1[U][R];
#pragma GCC unroll 8
    for (int u = 0; u < U; ++u)
#pragma GCC unroll 3
        for (int r = 0; r < R; ++r) c0[u][r] = c1[u][r] = _mm512_setzero_si512();
    const int64_t lda = t.lda;
    const uint32_t* b = t.b;
    // All of K from t.a, or segment by segment (a direct convolution's taps, GemmTileOf::a_seg).
    const int64_t segs = t.a_seg ? t.kc / t.a_seg_len : 1, seg_len = t.a_seg ? t.a_seg_len : t.kc;
    for (int64_t s = 0; s < segs; ++s) {
    const U8Quad* a = t.a_seg ? t.a + t.a_seg[s] / 4 : t.a;
    int64_t q = 0;
    for (; q + U <= seg_len; q += U) {
#pragma GCC unroll 8
        for (int u = 0; u < U; ++u) {
            const __m512i b0 = _mm512_load_si512(b + u * kPanel);
            const __m512i b1 = _mm512_load_si512(b + u * kPanel + 16);
#pragma GCC unroll 3
            for (int r = 0; r < R; ++r) {
                const __m512i av = bcast(a + r * lda + u);
                dpbusd(c0[u][r], av, b0);
                dpbusd(c1[u][r], av, b1);
            }
        }
        a += U;
        b += U * kPanel;
    }
    for (; q < seg_len; ++q) {
        const __m512i b0 = _mm512_load_si512(b);
        const __m512i b1 = _mm512_load_si512(b + 16);
#pragma GCC unroll 3
        for (int r = 0; r < R; ++r) {
            const __m512i av = bcast(a + r * lda);
            dpbusd(c0[0][r], av, b0);
            dpbusd(c1[0][r], av, b1);
        }
        a += 1;
        b += kPanel;
    }
    }
#pragma GCC unroll 8
    for (int u = 1; u < U; ++u)
#pragma GCC unroll 3
        for (int r = 0; r < R; ++r) {
            c0[0][r] = _mm512_add_epi32(c0[0][r], c0[u][r]);
            c1[0][r] = _mm512_add_epi32(c1[0][r], c1[u][r]);
        }
    finish<R>(c0[0], c1[0], t);
}

void run_tile(const Int8Tile& t) {
    switch (t.mr) {
        case 1: tile_short<1, 8>(t); break;
        case 2: tile_short<2, 4>(t); break;
        case 3: tile_short<3, 2>(t); break;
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

Int8Kernel gemm_int8_kernel_avx512() { return Int8Kernel{kMr, kPanel, &run_tile}; }

// As int8_quantize_rows_avx2: per row the range [min(0, min x), max(0, max x)] (min and max are
// exact, so the vector width and the two chains change no value), then the codes with the
// current rounding (to nearest even, as nearbyint), clamped to 0..255, K padded with the zero
// point. The masked tail loads zeros, which cannot move a range that already holds 0.
void int8_quantize_rows_avx512(const float* src, int64_t lds, int64_t rows, int64_t K, uint8_t* dst, int64_t ldd,
                               float* scales, int32_t* zeros) {
    const int64_t padded = (K + 3) / 4 * 4;
    const __m512 inf = _mm512_set1_ps(INFINITY);
    const __m512i q0 = _mm512_setzero_si512(), q255 = _mm512_set1_epi32(255);
    for (int64_t r = 0; r < rows; ++r) {
        const float* s = src + r * lds;
        uint8_t* d = dst + r * ldd;
        __m512 lo0 = _mm512_setzero_ps(), hi0 = lo0, lo1 = lo0, hi1 = lo0;
        __mmask16 bad = 0;
        int64_t k = 0;
        for (; k + 32 <= K; k += 32) {
            const __m512 x = _mm512_loadu_ps(s + k), y = _mm512_loadu_ps(s + k + 16);
            bad |= _mm512_cmp_ps_mask(_mm512_abs_ps(x), inf, _CMP_NLT_UQ) |
                   _mm512_cmp_ps_mask(_mm512_abs_ps(y), inf, _CMP_NLT_UQ);   // inf or NaN
            lo0 = _mm512_min_ps(lo0, x);
            hi0 = _mm512_max_ps(hi0, x);
            lo1 = _mm512_min_ps(lo1, y);
            hi1 = _mm512_max_ps(hi1, y);
        }
        for (; k < K; k += 16) {
            const __mmask16 m = K - k >= 16 ? __mmask16(0xffff) : __mmask16((1u << (K - k)) - 1);
            const __m512 x = _mm512_maskz_loadu_ps(m, s + k);
            bad |= _mm512_cmp_ps_mask(_mm512_abs_ps(x), inf, _CMP_NLT_UQ);
            lo0 = _mm512_min_ps(lo0, x);
            hi0 = _mm512_max_ps(hi0, x);
        }
        const float lo = _mm512_reduce_min_ps(_mm512_min_ps(lo0, lo1));
        const float hi = _mm512_reduce_max_ps(_mm512_max_ps(hi0, hi1));
        const bool finite = bad == 0;
        if (!finite || hi == lo) {
            std::memset(d, 0, static_cast<size_t>(padded));
            scales[r] = finite ? 0.f : NAN;
            zeros[r] = 0;
            continue;
        }
        const float inv = 255.f / (hi - lo);
        const int zp = static_cast<int>(std::nearbyint(-lo * inv));
        const __m512 vinv = _mm512_set1_ps(inv);
        const __m512i vz = _mm512_set1_epi32(zp);
        for (k = 0; k < K; k += 16) {
            const __mmask16 m = K - k >= 16 ? __mmask16(0xffff) : __mmask16((1u << (K - k)) - 1);
            __m512i q = _mm512_add_epi32(_mm512_cvtps_epi32(_mm512_mul_ps(_mm512_maskz_loadu_ps(m, s + k), vinv)), vz);
            q = _mm512_min_epi32(_mm512_max_epi32(q, q0), q255);
            _mm_mask_storeu_epi8(d + k, m, _mm512_cvtepi32_epi8(q));
        }
        for (k = K; k < padded; ++k) d[k] = static_cast<uint8_t>(zp);
        scales[r] = (hi - lo) / 255.f;
        zeros[r] = zp;
    }
}

}  // namespace gemm_detail
}  // namespace exot
