// The softmax weights of int8 attention as uint8 codes, in one pass per row after its maximum
// (attention_codes_avx2.cpp, attention_codes_avx512.cpp; the portable loop is in
// attention_int8.cpp). Declarations only: this header is included under different ISA flags.
//
// For each of `rows` rows of n scores x (ldx apart): m = max x, e = exp(x - m) in (0, 1],
// codes[r * ldc + i] = round(255 e) and sums[r] = the sum of e. exp is a degree-4 polynomial on
// the reduced argument (relative error about 4e-5, 1% of a code step), as the codes keep 8 bits:
// the libm-accurate exp of the softmax kernels cost 2.5x as much here. A NaN score makes the
// row's sum NaN. codes past n are not written.
#pragma once

#include <cstdint>

namespace exot {
namespace x86 {

void softmax_codes_avx2(int64_t rows, int64_t n, const float* x, int64_t ldx, uint8_t* codes, int64_t ldc,
                        float* sums);
void softmax_codes_avx512(int64_t rows, int64_t n, const float* x, int64_t ldx, uint8_t* codes, int64_t ldc,
                          float* sums);

}  // namespace x86
}  // namespace exot
