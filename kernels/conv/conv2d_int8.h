// A prepared convolution switched to int8 weights (kernels/gemm/gemm_int8.h): the frozen batch
// norm and a bias row are folded into the weights before they are quantised per output channel,
// the bias stays fp32, and conv2d_nhwc then runs one int8 GEMM (A's rows quantised per output
// pixel as the GEMM stages them) with a bias / residual / relu epilogue. int8 layers take the
// row paths (1x1 in place, generated or materialised rows), never the tap path.
#pragma once

#include "kernels/conv/conv2d.h"

namespace exot {

void convert_to_int8(Conv2dLayer& c);

}  // namespace exot
