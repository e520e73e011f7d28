// AVX2 body of the GEMM's post-sum affine step (see post_affine_x86.h).
#include <immintrin.h>

#include "kernels/x86/post_affine_x86.h"

namespace exot {
namespace gemm_detail {

void post_affine_tile_avx2(int rows, int cols, float* c, int64_t ldc, const float* scale, const float* shift,
                           const float* res, int64_t ldr, bool relu) {
    const __m256 zero = _mm256_setzero_ps();
    for (int r = 0; r < rows; ++r) {
        float* cr = c + r * ldc;
        const float* rr = res ? res + r * ldr : nullptr;
        int j = 0;
        for (; j + 8 <= cols; j += 8) {
            __m256 v = _mm256_loadu_ps(cr + j);
            if (scale) {
                v = _mm256_mul_ps(v, _mm256_loadu_ps(scale + j));
                __asm__("" : "+x"(v));   // no fused multiply-add across this point
                v = _mm256_add_ps(v, _mm256_loadu_ps(shift + j));
            }
            if (rr) v = _mm256_add_ps(v, _mm256_loadu_ps(rr + j));
            if (relu) v = _mm256_max_ps(v, zero);
            _mm256_storeu_ps(cr + j, v);
        }
        for (; j < cols; ++j) {
            float v = cr[j];
            if (scale) {
                v = v * scale[j];
                __asm__("" : "+x"(v));
                v = v + shift[j];
            }
            if (rr) v = v + rr[j];
            if (relu) v = v > 0.f ? v : 0.f;
            cr[j] = v;
        }
    }
}

}  // namespace gemm_detail
}  // namespace exot
