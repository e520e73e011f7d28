// Register-only AVX2 int8 loop: the int8 kernel's step at that level, vpmaddubsw + vpmaddwd (by
// ones) + vpaddd, on 4 independent accumulators (each step 32 int8 multiply-adds, 64 ops): the
// peak of --precision int8 at the avx2 level.
#include <immintrin.h>

#include "bench/fma_peak.h"

namespace exot {
namespace x86 {

double int8_madd_loop_avx2(long iters) {
    constexpr int kAcc = 4;
    __m256i c[kAcc];
    for (int i = 0; i < kAcc; ++i) c[i] = _mm256_set1_epi32(i);
    __m256i a = _mm256_set1_epi32(0x01010101), b = _mm256_set1_epi32(0x00000001);
    __m256i ones = _mm256_set1_epi16(1);
    for (long it = 0; it < iters; ++it) {
#pragma GCC unroll 4
        for (int i = 0; i < kAcc; ++i)
            c[i] = _mm256_add_epi32(c[i], _mm256_madd_epi16(_mm256_maddubs_epi16(a, b), ones));
        __asm__ volatile("" : "+x"(a), "+x"(b), "+x"(ones));
    }
    __m256i s = c[0];
    for (int i = 1; i < kAcc; ++i) s = _mm256_add_epi32(s, c[i]);
    alignas(32) int lanes[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), s);
    volatile int sink = lanes[0] + lanes[7];
    (void)sink;
    return double(iters) * kAcc * 32 * 2;
}

}  // namespace x86
}  // namespace exot
