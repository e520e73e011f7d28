// softmax_codes (attention_codes.h) with AVX-512: 16 scores a vector, masked tails.

// GCC 12 reports the _mm512_undefined_*() inside its own masked intrinsics as uninitialised (a
// false positive, as in kernels/x86/vec_avx512.h).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"

#include <immintrin.h>

#include <cmath>

#include "kernels/attention/x86/attention_codes.h"

namespace exot {
namespace x86 {
namespace {

__mmask16 tail(int64_t n) { return n >= 16 ? __mmask16(0xffff) : static_cast<__mmask16>((1u << n) - 1u); }

// exp(d) for d <= 0 (NaN stays NaN): d = n ln2 + r, |r| <= ln2 / 2, e^r by its Taylor polynomial
// of degree 4, times 2^n by scalef (which flushes very negative n to 0).
__m512 exp_nonpositive(__m512 d) {
    d = _mm512_max_ps(_mm512_set1_ps(-100.0f), d);   // second operand: a NaN d is kept
    const __m512 n = _mm512_roundscale_ps(_mm512_mul_ps(d, _mm512_set1_ps(1.44269504f)),
                                          _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    const __m512 r = _mm512_fnmadd_ps(n, _mm512_set1_ps(0.693147181f), d);
    __m512 p = _mm512_fmadd_ps(_mm512_set1_ps(1.0f / 24), r, _mm512_set1_ps(1.0f / 6));
    p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(0.5f));
    p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.0f));
    p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.0f));
    return _mm512_scalef_ps(p, n);
}

}  // namespace

void softmax_codes_avx512(int64_t rows, int64_t n, const float* x, int64_t ldx, uint8_t* codes, int64_t ldc,
                          float* sums) {
    const __m512 k255 = _mm512_set1_ps(255.0f);
    for (int64_t row = 0; row < rows; ++row) {
        const float* xr = x + row * ldx;
        uint8_t* cr = codes + row * ldc;
        __m512 mv = _mm512_set1_ps(-INFINITY);
        for (int64_t i = 0; i < n; i += 16)
            mv = _mm512_max_ps(mv, _mm512_mask_loadu_ps(_mm512_set1_ps(-INFINITY), tail(n - i), xr + i));
        const __m512 m = _mm512_set1_ps(_mm512_reduce_max_ps(mv));
        __m512 sum = _mm512_setzero_ps();
        for (int64_t i = 0; i < n; i += 16) {
            const __mmask16 k = tail(n - i);
            const __m512 e = _mm512_maskz_mov_ps(k, exp_nonpositive(_mm512_sub_ps(_mm512_maskz_loadu_ps(k, xr + i), m)));
            sum = _mm512_add_ps(sum, e);
            const __m512i c = _mm512_cvtps_epi32(_mm512_mul_ps(e, k255));   // to nearest even
            _mm_mask_storeu_epi8(cr + i, k, _mm512_cvtusepi32_epi8(c));
        }
        // A NaN score: reduce_max may drop it, the sum does not (max(-100, NaN) is NaN).
        sums[row] = _mm512_reduce_add_ps(sum);
    }
}

}  // namespace x86
}  // namespace exot
