// Register-only AVX2 int8 loop: the int8 kernel's step at that level, vpmaddubsw + vpmaddwd (by
// ones) + vpaddd, on 6 independent accumulators (each step 32 int8 multiply-adds, 64 ops): the
// peak of --precision int8 at the avx2 level. Every accumulator gets its own (a, b) pair: with
// one pair the compiler computed the product once per iteration and only the adds were repeated,
// which counted 4 steps for 1 (a peak far above what the instructions can do). 6 named
// accumulators, 3 a, 2 b, the ones and 2 temporaries fit the 16 ymm registers.
#include <immintrin.h>

#include "bench/fma_peak.h"

namespace exot {
namespace x86 {

// One step: the accumulator tied to its register, so it is neither copied nor spilled.
#define EXOT_MADD_STEP(c, a, b)                                                              \
    do {                                                                                     \
        const __m256i p_ = _mm256_madd_epi16(_mm256_maddubs_epi16(a, b), ones);              \
        __asm__("vpaddd %1, %0, %0" : "+x"(c) : "x"(p_));                                    \
    } while (0)

double int8_madd_loop_avx2(long iters) {
    __m256i c0 = _mm256_set1_epi32(0), c1 = _mm256_set1_epi32(1), c2 = _mm256_set1_epi32(2),
            c3 = _mm256_set1_epi32(3), c4 = _mm256_set1_epi32(4), c5 = _mm256_set1_epi32(5);
    __m256i a0 = _mm256_set1_epi32(0x01010101), a1 = _mm256_set1_epi32(0x02020202), a2 = _mm256_set1_epi32(0x03030303);
    __m256i b0 = _mm256_set1_epi32(0x00000001), b1 = _mm256_set1_epi32(0x00000100);
    __m256i ones = _mm256_set1_epi16(1);
    for (long it = 0; it < iters; ++it) {
        EXOT_MADD_STEP(c0, a0, b0);
        EXOT_MADD_STEP(c1, a1, b0);
        EXOT_MADD_STEP(c2, a2, b0);
        EXOT_MADD_STEP(c3, a0, b1);
        EXOT_MADD_STEP(c4, a1, b1);
        EXOT_MADD_STEP(c5, a2, b1);
        // Opaque to the optimiser, so the products are not hoisted out of the loop.
        __asm__ volatile("" : "+x"(a0), "+x"(a1), "+x"(a2), "+x"(b0), "+x"(b1), "+x"(ones));
    }
    __m256i s = _mm256_add_epi32(_mm256_add_epi32(_mm256_add_epi32(c0, c1), _mm256_add_epi32(c2, c3)),
                                 _mm256_add_epi32(c4, c5));
    alignas(32) int lanes[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), s);
    volatile int sink = lanes[0] + lanes[7];
    (void)sink;
    return double(iters) * 6 * 32 * 2;
}

#undef EXOT_MADD_STEP

}  // namespace x86
}  // namespace exot
