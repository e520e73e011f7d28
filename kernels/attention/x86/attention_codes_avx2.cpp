// softmax_codes (attention_codes.h) with AVX2 + FMA: 8 scores a vector, masked tails.
#include <immintrin.h>

#include <cmath>
#include <cstring>

#include "kernels/attention/x86/attention_codes.h"

namespace exot {
namespace x86 {
namespace {

__m256i lanes(int64_t n) {
    return _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(n < 8 ? n : 8)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
}

// exp(d) for d <= 0 (NaN stays NaN), as the AVX-512 form; 2^n from the exponent bits, with d
// clamped at -87 so that n >= -126 stays a normal power of two.
__m256 exp_nonpositive(__m256 d) {
    d = _mm256_max_ps(_mm256_set1_ps(-87.0f), d);   // second operand: a NaN d is kept
    const __m256 n = _mm256_round_ps(_mm256_mul_ps(d, _mm256_set1_ps(1.44269504f)),
                                     _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    const __m256 r = _mm256_fnmadd_ps(n, _mm256_set1_ps(0.693147181f), d);
    __m256 p = _mm256_fmadd_ps(_mm256_set1_ps(1.0f / 24), r, _mm256_set1_ps(1.0f / 6));
    p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(0.5f));
    p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f));
    p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f));
    const __m256i pow2 = _mm256_slli_epi32(_mm256_add_epi32(_mm256_cvtps_epi32(n), _mm256_set1_epi32(127)), 23);
    return _mm256_mul_ps(p, _mm256_castsi256_ps(pow2));
}

float hsum(__m256 v) {
    __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    s = _mm_add_ps(s, _mm_movehl_ps(s, s));
    s = _mm_add_ss(s, _mm_shuffle_ps(s, s, 0x55));
    return _mm_cvtss_f32(s);
}

float hmax(__m256 v) {
    __m128 s = _mm_max_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    s = _mm_max_ps(s, _mm_movehl_ps(s, s));
    s = _mm_max_ss(s, _mm_shuffle_ps(s, s, 0x55));
    return _mm_cvtss_f32(s);
}

}  // namespace

void softmax_codes_avx2(int64_t rows, int64_t n, const float* x, int64_t ldx, uint8_t* codes, int64_t ldc,
                        float* sums) {
    const __m256 k255 = _mm256_set1_ps(255.0f);
    const __m256 ninf = _mm256_set1_ps(-INFINITY);
    // Byte 0 of each int32 lane to the low 4 bytes of its 128-bit half.
    const __m256i low_bytes = _mm256_setr_epi8(0, 4, 8, 12, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1,   //
                                               0, 4, 8, 12, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
    for (int64_t row = 0; row < rows; ++row) {
        const float* xr = x + row * ldx;
        uint8_t* cr = codes + row * ldc;
        __m256 mv = ninf;
        for (int64_t i = 0; i < n; i += 8) {
            const __m256i k = lanes(n - i);
            mv = _mm256_max_ps(mv, _mm256_blendv_ps(ninf, _mm256_maskload_ps(xr + i, k), _mm256_castsi256_ps(k)));
        }
        const __m256 m = _mm256_set1_ps(hmax(mv));
        __m256 sum = _mm256_setzero_ps();
        for (int64_t i = 0; i < n; i += 8) {
            const __m256i k = lanes(n - i);
            const __m256 e = _mm256_and_ps(_mm256_castsi256_ps(k), exp_nonpositive(_mm256_sub_ps(_mm256_maskload_ps(xr + i, k), m)));
            sum = _mm256_add_ps(sum, e);
            // e <= 1, so the codes fit a byte: no saturation needed.
            const __m256i c = _mm256_shuffle_epi8(_mm256_cvtps_epi32(_mm256_mul_ps(e, k255)), low_bytes);
            const uint32_t lo = static_cast<uint32_t>(_mm256_extract_epi32(c, 0));
            const uint32_t hi = static_cast<uint32_t>(_mm256_extract_epi32(c, 4));
            const uint64_t eight = uint64_t(lo) | (uint64_t(hi) << 32);
            if (n - i >= 8) {
                std::memcpy(cr + i, &eight, 8);
            } else {
                for (int64_t j = 0; j < n - i; ++j) cr[i + j] = static_cast<uint8_t>(eight >> (8 * j));
            }
        }
        sums[row] = hsum(sum);
    }
}

}  // namespace x86
}  // namespace exot
