// Register-only AVX512_VNNI loop: 16 independent vpdpbusd zmm accumulators (each instruction
// 64 int8 multiply-adds, 128 ops): the peak of --precision int8 at the avx512 level.
#include <immintrin.h>

#include "bench/fma_peak.h"

namespace exot {
namespace x86 {

double int8_dot_loop_avx512(long iters) {
    __m512i c[16];
    for (int i = 0; i < 16; ++i) c[i] = _mm512_set1_epi32(i);
    __m512i a = _mm512_set1_epi32(0x01010101), b = _mm512_set1_epi32(0x00000001);
    for (long it = 0; it < iters; ++it) {
#pragma GCC unroll 16
        for (int i = 0; i < 16; ++i) c[i] = _mm512_dpbusd_epi32(c[i], a, b);
        // Opaque to the optimiser, so the products are not hoisted out of the loop.
        __asm__ volatile("" : "+v"(a), "+v"(b));
    }
    __m512i s = c[0];
    for (int i = 1; i < 16; ++i) s = _mm512_add_epi32(s, c[i]);
    volatile int sink = _mm512_reduce_add_epi32(s);
    (void)sink;
    return double(iters) * 16 * 64 * 2;
}

}  // namespace x86
}  // namespace exot
