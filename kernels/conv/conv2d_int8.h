// A prepared convolution switched to int8 weights (kernels/gemm/gemm_int8.h): the frozen batch
// norm and a bias row are folded into the weights before they are quantised per output channel,
// the bias stays fp32, and conv2d_nhwc then runs one int8 GEMM with a bias / residual / relu
// epilogue. Two ways of coding the activations:
//   - 1x1 convolutions and the stem take the row paths: each output pixel's row quantised with
//     its own scale as the GEMM stages it (in place, gathered, generated or materialised rows);
//   - kxk convolutions over cin = 16n take the tap path: the input is coded once into a padded
//     uint8 copy with one scale for the whole map (int8_tensor_code; the border is the zero
//     point), and the kernel reads each tap's channels from it in place, as the fp32 tap path
//     does. Per-row scales cannot be used there: an output pixel's taps are other pixels, and
//     all products of one sum must share the row's scale. Measured on the seed-1 ST50 fixture,
//     against per-row scales: feature 1.87% instead of 1.66% relative L2 of fp32, scores 1.31%
//     instead of 1.26% (the stem stays per row: with it per tensor too, 1.99%).
#pragma once

#include "kernels/conv/conv2d.h"

namespace exot {

// Whether an int8 layer of this shape takes the tap path.
bool int8_tap_path(const Conv2dShape& s);

// Quantises c's weights; a tap-path layer's K order becomes (ky, kx, ci), whatever its fp32
// order was, so that a tap's channels are one segment of up to 256.
void convert_to_int8(Conv2dLayer& c);

}  // namespace exot
