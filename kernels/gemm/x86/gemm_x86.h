// The x86 microkernels of the GEMM driver (kernels/gemm/gemm_driver.h), each in a translation
// unit built with its ISA's flags and chosen at run time. Declarations only: this header is
// included under different flags, so it holds no inline code.
#pragma once

#include <cstdint>

#include "kernels/gemm/gemm_tile.h"

namespace exot {
namespace gemm_detail {

GemmKernel gemm_kernel_avx512();        // 14 x 32, needs panels of 32 (gemm_avx512.cpp)
GemmKernel gemm_kernel_avx2();          // 6 x 16, any panel width that is a multiple of 16 (gemm_avx2.cpp)
Bf16Kernel gemm_bf16_kernel_avx512();   // 14 x 32, vdpbf16ps (gemm_bf16_avx512.cpp)
Int8Kernel gemm_int8_kernel_avx512();   // 14 x 32, AVX512_VNNI vpdpbusd zmm (gemm_int8_avx512.cpp)
Int8Kernel gemm_int8_kernel_avxvnni();  // 6 x 16, AVX-VNNI {vex} vpdpbusd ymm (gemm_int8_avxvnni.cpp)
Int8Kernel gemm_int8_kernel_avx2();     // 4 x 16, vpmaddubsw + vpmaddwd, 7-bit weights (gemm_int8_avx2.cpp)

// int8_quantize_rows (gemm_int8.h) with AVX2 (gemm_int8_avx2.cpp).
void int8_quantize_rows_avx2(const float* src, int64_t lds, int64_t rows, int64_t K, uint8_t* dst, int64_t ldd,
                             float* scales, int32_t* zeros);
// The same with AVX-512 (gemm_int8_avx512.cpp): 16 floats a vector, masked tails; the same bytes.
void int8_quantize_rows_avx512(const float* src, int64_t lds, int64_t rows, int64_t K, uint8_t* dst, int64_t ldd,
                               float* scales, int32_t* zeros);

// int8_quantize_with (gemm_int8.h) with AVX2: codes with a given reciprocal scale and zero point.
void int8_quantize_with_avx2(float inv, int32_t zero, const float* src, int64_t n, uint8_t* dst);
// The range [min(0, min x), max(0, max x)] of n floats with AVX2; false if one is inf or NaN.
bool int8_range_avx2(const float* src, int64_t n, float* lo, float* hi);

// pack_int8_strided (gemm_int8.h) with AVX2 (gemm_int8_pack_avx2.cpp), the same bytes: B[k][n]
// at b[k * ld_k + n] (rows contiguous) or at b[k + n * ld_n] (columns contiguous), coded per
// column into the panels at `words` (k quads of `width` words each); writes every word of the
// N columns, their scales and their code sums.
void int8_pack_rows_avx2(const float* b, int64_t K, int64_t N, int64_t ld_k, int width, int qmax, uint32_t* words,
                         float* scale, int32_t* sum);
void int8_pack_columns_avx2(const float* b, int64_t K, int64_t N, int64_t ld_n, int width, int qmax, uint32_t* words,
                            float* scale, int32_t* sum);

// AVX512_BF16 conversion of rows (see bf16_convert_rows in gemm_bf16.h).
void bf16_convert_rows_avx512(const float* src, int64_t lds, int64_t rows, int64_t K, uint16_t* dst, int64_t ldd);

}  // namespace gemm_detail
}  // namespace exot
