// Register-only AVX2 FMA loop: 12 independent accumulators in named variables.
#include <immintrin.h>

#include "bench/fma_peak.h"

namespace exot {
namespace x86 {

double fma_loop_avx2(long iters) {
    __m256 c0 = _mm256_set1_ps(0.001f * 0);
    __m256 c1 = _mm256_set1_ps(0.001f * 1);
    __m256 c2 = _mm256_set1_ps(0.001f * 2);
    __m256 c3 = _mm256_set1_ps(0.001f * 3);
    __m256 c4 = _mm256_set1_ps(0.001f * 4);
    __m256 c5 = _mm256_set1_ps(0.001f * 5);
    __m256 c6 = _mm256_set1_ps(0.001f * 6);
    __m256 c7 = _mm256_set1_ps(0.001f * 7);
    __m256 c8 = _mm256_set1_ps(0.001f * 8);
    __m256 c9 = _mm256_set1_ps(0.001f * 9);
    __m256 c10 = _mm256_set1_ps(0.001f * 10);
    __m256 c11 = _mm256_set1_ps(0.001f * 11);
    const __m256 a = _mm256_set1_ps(0.999999f), b = _mm256_set1_ps(1e-7f);
    for (long it = 0; it < iters; ++it) {
        c0 = _mm256_fmadd_ps(c0, a, b);
        c1 = _mm256_fmadd_ps(c1, a, b);
        c2 = _mm256_fmadd_ps(c2, a, b);
        c3 = _mm256_fmadd_ps(c3, a, b);
        c4 = _mm256_fmadd_ps(c4, a, b);
        c5 = _mm256_fmadd_ps(c5, a, b);
        c6 = _mm256_fmadd_ps(c6, a, b);
        c7 = _mm256_fmadd_ps(c7, a, b);
        c8 = _mm256_fmadd_ps(c8, a, b);
        c9 = _mm256_fmadd_ps(c9, a, b);
        c10 = _mm256_fmadd_ps(c10, a, b);
        c11 = _mm256_fmadd_ps(c11, a, b);
    }
    __m256 s = c0;
    s = _mm256_add_ps(s, c1);
    s = _mm256_add_ps(s, c2);
    s = _mm256_add_ps(s, c3);
    s = _mm256_add_ps(s, c4);
    s = _mm256_add_ps(s, c5);
    s = _mm256_add_ps(s, c6);
    s = _mm256_add_ps(s, c7);
    s = _mm256_add_ps(s, c8);
    s = _mm256_add_ps(s, c9);
    s = _mm256_add_ps(s, c10);
    s = _mm256_add_ps(s, c11);
    float out[8];
    _mm256_storeu_ps(out, s);
    volatile float sink = out[0];
    (void)sink;
    return double(iters) * 12 * 8 * 2;
}

}  // namespace x86
}  // namespace exot
