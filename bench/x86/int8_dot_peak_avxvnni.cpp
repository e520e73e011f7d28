// Register-only AVX-VNNI loop: 12 independent {vex} vpdpbusd ymm accumulators (each instruction
// 32 int8 multiply-adds, 64 ops): the peak of --precision int8 at the avxvnni level.
#include <immintrin.h>

#include "bench/fma_peak.h"

namespace exot {
namespace x86 {

double int8_dot_loop_avxvnni(long iters) {
    __m256i c[12];
    for (int i = 0; i < 12; ++i) c[i] = _mm256_set1_epi32(i);
    __m256i a = _mm256_set1_epi32(0x01010101), b = _mm256_set1_epi32(0x00000001);
    for (long it = 0; it < iters; ++it) {
#pragma GCC unroll 12
        for (int i = 0; i < 12; ++i) c[i] = _mm256_dpbusd_avx_epi32(c[i], a, b);
        __asm__ volatile("" : "+x"(a), "+x"(b));
    }
    __m256i s = c[0];
    for (int i = 1; i < 12; ++i) s = _mm256_add_epi32(s, c[i]);
    alignas(32) int lanes[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), s);
    volatile int sink = lanes[0] + lanes[7];
    (void)sink;
    return double(iters) * 12 * 32 * 2;
}

}  // namespace x86
}  // namespace exot
