// AVX2 forms of pack_int8_strided's two run-time cases (gemm_int8.h): the same bytes, scales and
// sums as its plain loop. Attention codes each head's K (columns contiguous) and V (rows
// contiguous) once per call, 16 times per encoder layer: the plain loop took 45 us a head.
#include <immintrin.h>

#include <cmath>
#include <cstdint>

#include "kernels/gemm/x86/gemm_x86.h"

namespace exot {
namespace gemm_detail {
namespace {

// Lanes [0, n) set (n in 0..8).
__m256i lane_mask(int64_t n) {
    const __m256i idx = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    return _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(n < 8 ? n : 8)), idx);
}

// Lanes holding a finite value, as all-ones.
__m256 finite_lanes(__m256 x) {
    const __m256 absx = _mm256_andnot_ps(_mm256_set1_ps(-0.0f), x);
    return _mm256_cmp_ps(absx, _mm256_set1_ps(INFINITY), _CMP_LT_OQ);   // false for NaN and inf
}

// round-to-nearest-even of x * inv, clamped to [-qmax, qmax], as int32 (the plain loop's
// nearbyint, min and max, in that order).
__m256i codes(__m256 x, __m256 inv, __m256 qmax) {
    const __m256 r = _mm256_round_ps(_mm256_mul_ps(x, inv), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    return _mm256_cvttps_epi32(_mm256_min_ps(qmax, _mm256_max_ps(_mm256_sub_ps(_mm256_setzero_ps(), qmax), r)));
}

int32_t hsum(__m256i v) {
    __m128i s = _mm_add_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
    s = _mm_add_epi32(s, _mm_shuffle_epi32(s, 0x4e));
    s = _mm_add_epi32(s, _mm_shuffle_epi32(s, 0xb1));
    return _mm_cvtsi128_si32(s);
}

float hmax(__m256 v) {
    __m128 m = _mm_max_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    m = _mm_max_ps(m, _mm_shuffle_ps(m, m, 0x4e));
    m = _mm_max_ps(m, _mm_shuffle_ps(m, m, 0xb1));
    return _mm_cvtss_f32(m);
}

}  // namespace

void int8_pack_rows_avx2(const float* b, int64_t K, int64_t N, int64_t ld_k, int width, int qmax_i, uint32_t* words,
                         float* scale, int32_t* sum) {
    const int64_t k_quads = (K + 3) / 4;
    const __m256 qmax = _mm256_set1_ps(static_cast<float>(qmax_i));
    const __m256 signbit = _mm256_set1_ps(-0.0f);
    const __m256i byte = _mm256_set1_epi32(0xff);
    for (int64_t n0 = 0; n0 < N; n0 += 8) {   // 8 columns never straddle a panel (width 16 or 32)
        const __m256i m = lane_mask(N - n0);
        __m256 amax = _mm256_setzero_ps();
        __m256 good = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
        for (int64_t k = 0; k < K; ++k) {
            const __m256 x = _mm256_maskload_ps(b + k * ld_k + n0, m);
            good = _mm256_and_ps(good, finite_lanes(x));
            amax = _mm256_max_ps(amax, _mm256_andnot_ps(signbit, x));
        }
        // A column with a non-finite value: codes 0 and scale NaN, as the plain loop.
        const __m256 positive = _mm256_and_ps(good, _mm256_cmp_ps(amax, _mm256_setzero_ps(), _CMP_GT_OQ));
        const __m256 inv = _mm256_and_ps(positive, _mm256_div_ps(qmax, amax));
        uint32_t* panel = words + (n0 / width) * k_quads * width + n0 % width;
        __m256i total = _mm256_setzero_si256();
        for (int64_t q = 0; q < k_quads; ++q) {
            __m256i word = _mm256_setzero_si256();
            for (int j = 0; j < 4; ++j) {
                const int64_t k = 4 * q + j;
                if (k >= K) break;   // K padded with zero codes
                const __m256 x = _mm256_and_ps(good, _mm256_maskload_ps(b + k * ld_k + n0, m));
                const __m256i c = codes(x, inv, qmax);
                total = _mm256_add_epi32(total, c);
                word = _mm256_or_si256(word, _mm256_slli_epi32(_mm256_and_si256(c, byte), 8 * j));
            }
            _mm256_maskstore_epi32(reinterpret_cast<int*>(panel + q * width), m, word);
        }
        const __m256 s = _mm256_blendv_ps(_mm256_set1_ps(NAN), _mm256_div_ps(amax, qmax), good);
        _mm256_maskstore_ps(scale + n0, m, s);
        _mm256_maskstore_epi32(reinterpret_cast<int*>(sum + n0), m, total);
    }
}

void int8_pack_columns_avx2(const float* b, int64_t K, int64_t N, int64_t ld_n, int width, int qmax_i,
                            uint32_t* words, float* scale, int32_t* sum) {
    const int64_t k_quads = (K + 3) / 4;
    const float qmax_f = static_cast<float>(qmax_i);
    const __m256 qmax = _mm256_set1_ps(qmax_f);
    const __m256 signbit = _mm256_set1_ps(-0.0f);
    // Byte 0 of each int32 code, per 128-bit lane: the lane's low word holds 4 consecutive k.
    const __m256i gather = _mm256_setr_epi8(0, 4, 8, 12, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1,   //
                                            0, 4, 8, 12, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1);
    for (int64_t n = 0; n < N; ++n) {
        const float* src = b + n * ld_n;
        __m256 amax = _mm256_setzero_ps();
        __m256 good = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
        for (int64_t k = 0; k < K; k += 8) {
            const __m256 x = _mm256_maskload_ps(src + k, lane_mask(K - k));
            good = _mm256_and_ps(good, finite_lanes(x));
            amax = _mm256_max_ps(amax, _mm256_andnot_ps(signbit, x));
        }
        const float a = hmax(amax);
        const bool finite = _mm256_movemask_ps(good) == 0xff;
        uint32_t* col = words + (n / width) * k_quads * width + n % width;
        if (!finite) {   // codes 0 and scale NaN, as the plain loop
            for (int64_t q = 0; q < k_quads; ++q) col[q * width] = 0;
            scale[n] = NAN;
            sum[n] = 0;
            continue;
        }
        const __m256 inv = _mm256_set1_ps(a > 0.f ? qmax_f / a : 0.f);
        __m256i total = _mm256_setzero_si256();
        for (int64_t k = 0; k < K; k += 8) {
            const __m256i c = codes(_mm256_maskload_ps(src + k, lane_mask(K - k)), inv, qmax);
            total = _mm256_add_epi32(total, c);
            const __m256i packed = _mm256_shuffle_epi8(c, gather);
            col[(k / 4) * width] = static_cast<uint32_t>(_mm256_extract_epi32(packed, 0));
            if (k / 4 + 1 < k_quads) col[(k / 4 + 1) * width] = static_cast<uint32_t>(_mm256_extract_epi32(packed, 4));
        }
        scale[n] = a / qmax_f;
        sum[n] = hsum(total);
    }
}

}  // namespace gemm_detail
}  // namespace exot
