// Plain AVX2 int8 GEMM microkernel: vpmaddubsw multiplies the uint8 A quads by the int8 B quads
// and adds adjacent pairs into int16, vpmaddwd by ones adds those pairs into int32 (4 products
// per lane, as vpdpbusd). vpmaddubsw saturates at 32767, so weights packed for this level keep
// 7 bits (|q| <= 64: 2 * 255 * 64 = 32640) and every sum stays exact. A 4 x 16 tile (8 ymm
// accumulators, 2 for B, the broadcast, the ones and the product). Also the AVX2 row
// quantisation of the int8 GEMM's A.
#include <immintrin.h>

#include <cmath>
#include <cstring>

#include "kernels/gemm/x86/gemm_int8_tile_ymm.h"
#include "kernels/gemm/x86/gemm_x86.h"

namespace exot {
namespace gemm_detail {
namespace {

struct Avx2Ops {
    static constexpr int kMr = 4;
    static __m256i dot(__m256i acc, __m256i a, __m256i b) {
        return _mm256_add_epi32(acc, _mm256_madd_epi16(_mm256_maddubs_epi16(a, b), _mm256_set1_epi16(1)));
    }
};

}  // namespace

Int8Kernel gemm_int8_kernel_avx2() { return Int8Kernel{Avx2Ops::kMr, 16, &run_tile<Avx2Ops>}; }

// The bytes of int8_quantize_rows' plain loop: x * (127 / max) rounded to nearest even
// (vcvtps2dq under the default rounding), clamped to +-127, + 128.
void int8_quantize_rows_avx2(const float* src, int64_t lds, int64_t rows, int64_t K, uint8_t* dst, int64_t ldd,
                             float* scales) {
    const int64_t padded = (K + 3) / 4 * 4;
    const __m256 sign = _mm256_set1_ps(-0.f);
    const __m256 inf = _mm256_set1_ps(INFINITY);
    for (int64_t r = 0; r < rows; ++r) {
        const float* s = src + r * lds;
        uint8_t* d = dst + r * ldd;
        __m256 vmax = _mm256_setzero_ps(), bad = _mm256_setzero_ps();
        int64_t k = 0;
        for (; k + 8 <= K; k += 8) {
            const __m256 a = _mm256_andnot_ps(sign, _mm256_loadu_ps(s + k));
            bad = _mm256_or_ps(bad, _mm256_cmp_ps(a, inf, _CMP_NLT_UQ));   // inf or NaN
            vmax = _mm256_max_ps(vmax, a);
        }
        alignas(32) float lanes[8];
        _mm256_store_ps(lanes, vmax);
        float amax = 0.f;
        for (float v : lanes) amax = amax > v ? amax : v;
        bool finite = _mm256_movemask_ps(bad) == 0;
        for (; k < K; ++k) {
            const float a = std::fabs(s[k]);
            if (!(a < INFINITY)) finite = false;
            amax = amax > a ? amax : a;
        }
        if (!finite || amax == 0.f) {
            std::memset(d, 128, static_cast<size_t>(padded));
            scales[r] = finite ? 0.f : NAN;
            continue;
        }
        const float inv = 127.f / amax;
        const __m256 vinv = _mm256_set1_ps(inv);
        const __m256i lo = _mm256_set1_epi32(-127), hi = _mm256_set1_epi32(127), off = _mm256_set1_epi32(128);
        for (k = 0; k + 8 <= K; k += 8) {
            __m256i q = _mm256_cvtps_epi32(_mm256_mul_ps(_mm256_loadu_ps(s + k), vinv));
            q = _mm256_add_epi32(_mm256_min_epi32(_mm256_max_epi32(q, lo), hi), off);
            const __m128i w = _mm_packus_epi32(_mm256_castsi256_si128(q), _mm256_extracti128_si256(q, 1));
            _mm_storel_epi64(reinterpret_cast<__m128i*>(d + k), _mm_packus_epi16(w, w));
        }
        for (; k < K; ++k) {
            float q = std::nearbyint(s[k] * inv);
            q = q < -127.f ? -127.f : (q > 127.f ? 127.f : q);
            d[k] = static_cast<uint8_t>(static_cast<int>(q) + 128);
        }
        for (; k < padded; ++k) d[k] = 128;
        scales[r] = amax / 127.f;
    }
}

}  // namespace gemm_detail
}  // namespace exot
