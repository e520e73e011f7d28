// A prepared convolution switched to bf16 weights (kernels/gemm/gemm_bf16.h): the frozen batch norm
// and a bias row are folded into the bf16 matrix and an fp32 bias, so conv2d_nhwc then runs one
// bf16 GEMM with a bias / residual / relu epilogue. The parity-order K blocks are dropped: they
// only matter at fp32 rounding level.
#pragma once

#include "kernels/conv/conv2d.h"

namespace exot {

void convert_to_bf16(Conv2dLayer& c);

}  // namespace exot
