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
    static void dot(__m256i& acc, __m256i a, __m256i b) {
        const __m256i p = _mm256_madd_epi16(_mm256_maddubs_epi16(a, b), _mm256_set1_epi16(1));
        __asm__("vpaddd %1, %0, %0" : "+x"(acc) : "x"(p));
    }
};

}  // namespace

Int8Kernel gemm_int8_kernel_avx2() { return Int8Kernel{Avx2Ops::kMr, 16, &run_tile<Avx2Ops>}; }

// The bytes of int8_quantize_with's plain loop (x * inv rounded to nearest even, + zero,
// clamped to 0..255), 8 values a step; the clamp makes the unsigned packs exact.
void int8_quantize_with_avx2(float inv, int32_t zero, const float* src, int64_t n, uint8_t* dst) {
    const __m256 vinv = _mm256_set1_ps(inv);
    const __m256i vz = _mm256_set1_epi32(zero), q0 = _mm256_setzero_si256(), q255 = _mm256_set1_epi32(255);
    int64_t k = 0;
    for (; k + 8 <= n; k += 8) {
        __m256i q = _mm256_add_epi32(_mm256_cvtps_epi32(_mm256_mul_ps(_mm256_loadu_ps(src + k), vinv)), vz);
        q = _mm256_min_epi32(_mm256_max_epi32(q, q0), q255);
        const __m128i w = _mm_packus_epi32(_mm256_castsi256_si128(q), _mm256_extracti128_si256(q, 1));
        _mm_storel_epi64(reinterpret_cast<__m128i*>(dst + k), _mm_packus_epi16(w, w));
    }
    for (; k < n; ++k) {
        const int q = static_cast<int>(std::nearbyint(src[k] * inv)) + zero;
        dst[k] = static_cast<uint8_t>(q < 0 ? 0 : q > 255 ? 255 : q);
    }
}

// [min(0, min x), max(0, max x)] of n floats, 16 a step in two independent chains (one chain
// waited on vminps' latency; min and max are exact, so the split changes no value); false when
// a value is inf or NaN.
bool int8_range_avx2(const float* s, int64_t n, float* lo_out, float* hi_out) {
    const __m256 sign = _mm256_set1_ps(-0.f);
    const __m256 inf = _mm256_set1_ps(INFINITY);
    __m256 vlo = _mm256_setzero_ps(), vhi = _mm256_setzero_ps(), bad = _mm256_setzero_ps();
    __m256 vlo2 = vlo, vhi2 = vhi, bad2 = bad;
    int64_t k = 0;
    for (; k + 16 <= n; k += 16) {
        const __m256 x = _mm256_loadu_ps(s + k), y = _mm256_loadu_ps(s + k + 8);
        bad = _mm256_or_ps(bad, _mm256_cmp_ps(_mm256_andnot_ps(sign, x), inf, _CMP_NLT_UQ));   // inf or NaN
        bad2 = _mm256_or_ps(bad2, _mm256_cmp_ps(_mm256_andnot_ps(sign, y), inf, _CMP_NLT_UQ));
        vlo = _mm256_min_ps(vlo, x);
        vhi = _mm256_max_ps(vhi, x);
        vlo2 = _mm256_min_ps(vlo2, y);
        vhi2 = _mm256_max_ps(vhi2, y);
    }
    vlo = _mm256_min_ps(vlo, vlo2);
    vhi = _mm256_max_ps(vhi, vhi2);
    bad = _mm256_or_ps(bad, bad2);
    for (; k + 8 <= n; k += 8) {
        const __m256 x = _mm256_loadu_ps(s + k);
        bad = _mm256_or_ps(bad, _mm256_cmp_ps(_mm256_andnot_ps(sign, x), inf, _CMP_NLT_UQ));
        vlo = _mm256_min_ps(vlo, x);
        vhi = _mm256_max_ps(vhi, x);
    }
    alignas(32) float los[8], his[8];
    _mm256_store_ps(los, vlo);
    _mm256_store_ps(his, vhi);
    float lo = 0.f, hi = 0.f;
    for (int i = 0; i < 8; ++i) {
        lo = lo < los[i] ? lo : los[i];
        hi = hi > his[i] ? hi : his[i];
    }
    bool finite = _mm256_movemask_ps(bad) == 0;
    for (; k < n; ++k) {
        if (!(std::fabs(s[k]) < INFINITY)) finite = false;
        lo = lo < s[k] ? lo : s[k];
        hi = hi > s[k] ? hi : s[k];
    }
    *lo_out = lo;
    *hi_out = hi;
    return finite;
}

// The bytes of int8_quantize_rows' plain loop: per row its range (int8_range_avx2), then the
// codes (int8_quantize_with_avx2), K padded with the zero point.
void int8_quantize_rows_avx2(const float* src, int64_t lds, int64_t rows, int64_t K, uint8_t* dst, int64_t ldd,
                             float* scales, int32_t* zeros) {
    const int64_t padded = (K + 3) / 4 * 4;
    for (int64_t r = 0; r < rows; ++r) {
        const float* s = src + r * lds;
        uint8_t* d = dst + r * ldd;
        float lo, hi;
        const bool finite = int8_range_avx2(s, K, &lo, &hi);
        if (!finite || hi == lo) {
            std::memset(d, 0, static_cast<size_t>(padded));
            scales[r] = finite ? 0.f : NAN;
            zeros[r] = 0;
            continue;
        }
        const float inv = 255.f / (hi - lo);
        const int zp = static_cast<int>(std::nearbyint(-lo * inv));
        int8_quantize_with_avx2(inv, zp, s, K, d);
        for (int64_t k = K; k < padded; ++k) d[k] = static_cast<uint8_t>(zp);
        scales[r] = (hi - lo) / 255.f;
        zeros[r] = zp;
    }
}

}  // namespace gemm_detail
}  // namespace exot
