// 8-lane float vector operations for the AVX2 kernels (include only from *_avx2.cpp).
// Same interface as VecAvx512 in vec_avx512.h.
#pragma once

#include <immintrin.h>

#include <cmath>
#include <cstdint>

namespace exot {
namespace x86 {
namespace {

struct VecAvx2 {
    using T = __m256;
    static constexpr int kWidth = 8;
    // 16 ymm registers: 12 accumulators leave room for operands without spills.
    static constexpr int kAccRegs = 12;
    static constexpr int kMaxColVecs = 2;
    // 5 keys x 2 accumulators: with 6, GCC spills one accumulator every iteration.
    static constexpr int kScoreKeys = 5;

    static T zero() { return _mm256_setzero_ps(); }
    static T set1(float x) { return _mm256_set1_ps(x); }
    static T load(const float* p) { return _mm256_loadu_ps(p); }
    static void store(float* p, T v) { _mm256_storeu_ps(p, v); }
    static __m256i tail_mask(int n) {
        // A sliding window over 8 ones then 8 zeros gives the first n lanes set.
        alignas(32) static const int32_t kBits[16] = {-1, -1, -1, -1, -1, -1, -1, -1, 0, 0, 0, 0, 0, 0, 0, 0};
        return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kBits + 8 - n));
    }
    static T load_partial(const float* p, int n) { return _mm256_maskload_ps(p, tail_mask(n)); }
    static void store_partial(float* p, T v, int n) { _mm256_maskstore_ps(p, tail_mask(n), v); }

    static T first_lanes(T v, int n) { return _mm256_and_ps(v, _mm256_castsi256_ps(tail_mask(n))); }

    static T add(T a, T b) { return _mm256_add_ps(a, b); }
    static T sub(T a, T b) { return _mm256_sub_ps(a, b); }
    static T mul(T a, T b) { return _mm256_mul_ps(a, b); }
    static T div(T a, T b) { return _mm256_div_ps(a, b); }
    static T fmadd(T a, T b, T c) { return _mm256_fmadd_ps(a, b, c); }
    static T max(T a, T b) { return _mm256_max_ps(a, b); }
    static T min(T a, T b) { return _mm256_min_ps(a, b); }
    static float reduce_add(T v) {
        __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
        s = _mm_add_ps(s, _mm_movehl_ps(s, s));
        s = _mm_add_ss(s, _mm_movehdup_ps(s));
        return _mm_cvtss_f32(s);
    }
    static float reduce_max(T v) {
        __m128 s = _mm_max_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
        s = _mm_max_ps(s, _mm_movehl_ps(s, s));
        s = _mm_max_ss(s, _mm_movehdup_ps(s));
        return _mm_cvtss_f32(s);
    }
    static T replace_neg_inf(T v, float repl) {
        const T m = _mm256_cmp_ps(v, _mm256_set1_ps(-INFINITY), _CMP_EQ_OQ);
        return _mm256_blendv_ps(v, _mm256_set1_ps(repl), m);
    }
    static T recip_or_zero(T v) {
        const T m = _mm256_cmp_ps(v, _mm256_setzero_ps(), _CMP_GT_OQ);
        return _mm256_and_ps(m, _mm256_div_ps(_mm256_set1_ps(1.0f), v));
    }

    // exp(x) as in VecAvx512::exp; without scalef, 2^n is applied as two exact power-of-two
    // factors so results in the denormal range are rounded once, like expf.
    static T exp(T x) {
        const T xc = _mm256_min_ps(_mm256_set1_ps(89.0f), _mm256_max_ps(_mm256_set1_ps(-104.0f), x));
        const T n = _mm256_round_ps(_mm256_mul_ps(xc, _mm256_set1_ps(1.44269504088896341f)),
                                    _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
        T r = _mm256_fnmadd_ps(n, _mm256_set1_ps(0.693145751953125f), xc);
        r = _mm256_fnmadd_ps(n, _mm256_set1_ps(1.428606765330187e-06f), r);
        T p = _mm256_set1_ps(1.9875691500e-4f);
        p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.3981999507e-3f));
        p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(8.3334519073e-3f));
        p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(4.1665795894e-2f));
        p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.6666665459e-1f));
        p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(5.0000001201e-1f));
        p = _mm256_fmadd_ps(p, _mm256_mul_ps(r, r), r);
        p = _mm256_add_ps(p, _mm256_set1_ps(1.0f));
        // n in [-150, 129]: both halves stay inside the normal exponent range.
        const __m256i ni = _mm256_cvtps_epi32(n);
        const __m256i n1 = _mm256_srai_epi32(ni, 1);
        const __m256i n2 = _mm256_sub_epi32(ni, n1);
        const __m256i bias = _mm256_set1_epi32(127);
        const T f1 = _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_add_epi32(n1, bias), 23));
        const T f2 = _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_add_epi32(n2, bias), 23));
        return _mm256_mul_ps(_mm256_mul_ps(p, f1), f2);
    }
};

}  // namespace
}  // namespace x86
}  // namespace exot
