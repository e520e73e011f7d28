// The GEMM's post-sum affine step (GemmEpilogue::post_scale / post_shift, then residual and
// relu) on one finished register tile, in AVX2 and AVX-512 (post_affine_avx2.cpp,
// post_affine_avx512.cpp). Internal to kernels/gemm.cpp.
//
// c[r*ldc + j] = relu((c * scale[j] + shift[j]) + res[r*ldr + j]) for r < rows, j < cols,
// each operation rounded on its own as PyTorch's separate elementwise ops: an empty asm
// between the multiply and the add keeps the compiler from fusing them (these files are
// built with -mfma). scale and shift may both be null (no affine step), res may be null.
#pragma once

#include <cstdint>

namespace exot {
namespace gemm_detail {

void post_affine_tile_avx2(int rows, int cols, float* c, int64_t ldc, const float* scale, const float* shift,
                           const float* res, int64_t ldr, bool relu);
void post_affine_tile_avx512(int rows, int cols, float* c, int64_t ldc, const float* scale, const float* shift,
                             const float* res, int64_t ldr, bool relu);

}  // namespace gemm_detail
}  // namespace exot
