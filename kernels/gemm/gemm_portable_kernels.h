// The microkernels in plain C++ (built for the baseline ISA): fp32 when the CPU has no AVX2,
// and bf16 products widened to fp32 when it has no AVX512_BF16 (an ISA limit lowered after the
// weights were converted), and int8 where no SIMD int8 kernel fits the panels.
#pragma once

#include "kernels/gemm/gemm_tile.h"

namespace exot {
namespace gemm_detail {

GemmKernel gemm_kernel_portable();        // 4 x 16 slices, any panel width that is a multiple of 16
Bf16Kernel gemm_bf16_kernel_portable();   // 4 x 32
Int8Kernel gemm_int8_kernel_portable();   // 4 x 16 or 32, exact int32 sums

}  // namespace gemm_detail
}  // namespace exot
