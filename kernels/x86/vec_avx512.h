// 16-lane float vector operations for the AVX-512 kernels (include only from *_avx512.cpp).
//
// The shared kernel bodies in ops_simd.h and attention_simd.h are templates over a struct like
// this one, so the AVX2 and AVX-512 variants keep one loop structure and differ only here.
#pragma once

// GCC 12 reports the _mm512_undefined_ps() inside its own masked intrinsics as uninitialised
// (a false positive at -O3 -Wall); the TUs that include this header are all AVX-512 kernels.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"

#include <immintrin.h>

#include <cmath>
#include <cstdint>

namespace exot {
namespace x86 {
namespace {

struct VecAvx512 {
    using T = __m512;
    static constexpr int kWidth = 16;
    // Accumulator registers a register tile may use (32 zmm, keep some for operands).
    static constexpr int kAccRegs = 24;
    // Widest column block of the P*V kernel, in vectors.
    static constexpr int kMaxColVecs = 4;
    // Keys per register tile of the attention scores (2 accumulators each).
    static constexpr int kScoreKeys = 12;

    static T zero() { return _mm512_setzero_ps(); }
    static T set1(float x) { return _mm512_set1_ps(x); }
    static T load(const float* p) { return _mm512_loadu_ps(p); }
    static void store(float* p, T v) { _mm512_storeu_ps(p, v); }
    static __mmask16 tail_mask(int n) { return static_cast<__mmask16>((1u << n) - 1u); }
    // n in [0, kWidth]; lanes past n read as 0 and are never touched in memory.
    static T load_partial(const float* p, int n) { return _mm512_maskz_loadu_ps(tail_mask(n), p); }
    static void store_partial(float* p, T v, int n) { _mm512_mask_storeu_ps(p, tail_mask(n), v); }

    // Lanes at or past n become 0.
    static T first_lanes(T v, int n) { return _mm512_maskz_mov_ps(tail_mask(n), v); }

    static T add(T a, T b) { return _mm512_add_ps(a, b); }
    static T sub(T a, T b) { return _mm512_sub_ps(a, b); }
    static T mul(T a, T b) { return _mm512_mul_ps(a, b); }
    static T div(T a, T b) { return _mm512_div_ps(a, b); }
    static T fmadd(T a, T b, T c) { return _mm512_fmadd_ps(a, b, c); }   // a*b + c
    static T max(T a, T b) { return _mm512_max_ps(a, b); }
    static T min(T a, T b) { return _mm512_min_ps(a, b); }
    static float reduce_add(T v) { return _mm512_reduce_add_ps(v); }
    static float reduce_max(T v) { return _mm512_reduce_max_ps(v); }
    // Lanes equal to -inf become `repl`.
    static T replace_neg_inf(T v, float repl) {
        const __mmask16 m = _mm512_cmp_ps_mask(v, _mm512_set1_ps(-INFINITY), _CMP_EQ_OQ);
        return _mm512_mask_blend_ps(m, v, _mm512_set1_ps(repl));
    }
    // 1/v where v > 0, else 0.
    static T recip_or_zero(T v) {
        const __mmask16 m = _mm512_cmp_ps_mask(v, _mm512_setzero_ps(), _CMP_GT_OQ);
        return _mm512_maskz_div_ps(m, _mm512_set1_ps(1.0f), v);
    }

    // exp(x): Cody-Waite reduction x = n*ln2 + r, |r| <= ln2/2, a degree-7 minimax-style
    // polynomial (Cephes coefficients) for e^r, then scalef for 2^n, which rounds once into the
    // denormal range and overflows to inf like expf. About 1 ulp; NaN propagates.
    static T exp(T x) {
        // max(c, x)/min(c, x) return x when x is NaN, so NaN survives the clamp.
        const T xc = _mm512_min_ps(_mm512_set1_ps(89.0f), _mm512_max_ps(_mm512_set1_ps(-104.0f), x));
        const T n = _mm512_roundscale_ps(_mm512_mul_ps(xc, _mm512_set1_ps(1.44269504088896341f)),
                                         _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
        T r = _mm512_fnmadd_ps(n, _mm512_set1_ps(0.693145751953125f), xc);
        r = _mm512_fnmadd_ps(n, _mm512_set1_ps(1.428606765330187e-06f), r);
        T p = _mm512_set1_ps(1.9875691500e-4f);
        p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.3981999507e-3f));
        p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(8.3334519073e-3f));
        p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(4.1665795894e-2f));
        p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.6666665459e-1f));
        p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(5.0000001201e-1f));
        p = _mm512_fmadd_ps(p, _mm512_mul_ps(r, r), r);
        p = _mm512_add_ps(p, _mm512_set1_ps(1.0f));
        return _mm512_scalef_ps(p, n);
    }
};

}  // namespace
}  // namespace x86
}  // namespace exot
