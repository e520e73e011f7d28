// Register-only AVX-VNNI loop: 12 independent {vex} vpdpbusd ymm accumulators (each instruction
// 32 int8 multiply-adds, 64 ops): the peak of --precision int8 at the avxvnni level. The
// instruction is inline asm tied to its accumulator: through the intrinsic GCC 12 copied the
// accumulators and stored half of them to the stack on every iteration (a peak too low).
#include <immintrin.h>

#include "bench/fma_peak.h"

namespace exot {
namespace x86 {

// One accumulator step, tied to its register.
#define EXOT_DPBUSD(c) __asm__("%{vex%} vpdpbusd %2, %1, %0" : "+x"(c) : "x"(a), "x"(b))

double int8_dot_loop_avxvnni(long iters) {
    // Named accumulators, not an array: GCC kept an array of them in memory around the asm.
    __m256i c0 = _mm256_set1_epi32(0), c1 = _mm256_set1_epi32(1), c2 = _mm256_set1_epi32(2),
            c3 = _mm256_set1_epi32(3), c4 = _mm256_set1_epi32(4), c5 = _mm256_set1_epi32(5),
            c6 = _mm256_set1_epi32(6), c7 = _mm256_set1_epi32(7), c8 = _mm256_set1_epi32(8),
            c9 = _mm256_set1_epi32(9), c10 = _mm256_set1_epi32(10), c11 = _mm256_set1_epi32(11);
    __m256i a = _mm256_set1_epi32(0x01010101), b = _mm256_set1_epi32(0x00000001);
    for (long it = 0; it < iters; ++it) {
        EXOT_DPBUSD(c0); EXOT_DPBUSD(c1); EXOT_DPBUSD(c2); EXOT_DPBUSD(c3);
        EXOT_DPBUSD(c4); EXOT_DPBUSD(c5); EXOT_DPBUSD(c6); EXOT_DPBUSD(c7);
        EXOT_DPBUSD(c8); EXOT_DPBUSD(c9); EXOT_DPBUSD(c10); EXOT_DPBUSD(c11);
    }
    __m256i s = _mm256_add_epi32(_mm256_add_epi32(_mm256_add_epi32(c0, c1), _mm256_add_epi32(c2, c3)),
                                 _mm256_add_epi32(_mm256_add_epi32(c4, c5), _mm256_add_epi32(c6, c7)));
    s = _mm256_add_epi32(s, _mm256_add_epi32(_mm256_add_epi32(c8, c9), _mm256_add_epi32(c10, c11)));
    alignas(32) int lanes[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), s);
    volatile int sink = lanes[0] + lanes[7];
    (void)sink;
    return double(iters) * 12 * 32 * 2;
}

#undef EXOT_DPBUSD

}  // namespace x86
}  // namespace exot
