// AVX-512 body of the GEMM's post-sum affine step (see post_affine_x86.h).
#include <immintrin.h>

#include "kernels/x86/post_affine_x86.h"

namespace exot {
namespace gemm_detail {

void post_affine_tile_avx512(int rows, int cols, float* c, int64_t ldc, const float* scale, const float* shift,
                             const float* res, int64_t ldr, bool relu) {
    const __m512 zero = _mm512_setzero_ps();
    for (int r = 0; r < rows; ++r) {
        float* cr = c + r * ldc;
        const float* rr = res ? res + r * ldr : nullptr;
        for (int j = 0; j < cols; j += 16) {
            const __mmask16 m = cols - j >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << (cols - j)) - 1);
            __m512 v = _mm512_maskz_loadu_ps(m, cr + j);
            if (scale) {
                v = _mm512_mul_ps(v, _mm512_maskz_loadu_ps(m, scale + j));
                __asm__("" : "+v"(v));   // no fused multiply-add across this point
                v = _mm512_add_ps(v, _mm512_maskz_loadu_ps(m, shift + j));
            }
            if (rr) v = _mm512_add_ps(v, _mm512_maskz_loadu_ps(m, rr + j));
            if (relu) v = _mm512_maskz_max_ps(m, v, zero);
            _mm512_mask_storeu_ps(cr + j, m, v);
        }
    }
}

}  // namespace gemm_detail
}  // namespace exot
