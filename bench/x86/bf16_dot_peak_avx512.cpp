// Register-only AVX512_BF16 loop: 16 independent vdpbf16ps accumulators (each instruction two
// multiply-adds per fp32 lane), the bf16 counterpart of fma_peak_avx512.cpp.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"

#include <immintrin.h>

#include "bench/fma_peak.h"

namespace exot {
namespace x86 {

double bf16_dot_loop_avx512(long iters) {
    __m512 c[16];
    for (int i = 0; i < 16; ++i) c[i] = _mm512_set1_ps(0.001f * float(i));
    __m512bh a = (__m512bh)_mm512_set1_epi32(0x3F7F3F7F), b = (__m512bh)_mm512_set1_epi32(0x33D633D6);  // ~1, ~1e-7
    for (long it = 0; it < iters; ++it) {
#pragma GCC unroll 16
        for (int i = 0; i < 16; ++i) c[i] = _mm512_dpbf16_ps(c[i], a, b);
        // Opaque to the optimiser, so the products are not hoisted out of the loop.
        __asm__ volatile("" : "+v"(a), "+v"(b));
    }
    __m512 s = c[0];
    for (int i = 1; i < 16; ++i) s = _mm512_add_ps(s, c[i]);
    volatile float sink = _mm512_reduce_add_ps(s);
    (void)sink;
    return double(iters) * 16 * 16 * 4;
}

}  // namespace x86
}  // namespace exot
