// 2-D convolution over channel-last feature maps ([H, W, C], batch 1) as GEMM:
// out[Ho*Wo, cout] = cols[Ho*Wo, kh*kw*cin] * W^T, where cols is the im2col matrix with its
// columns ordered (ky, kx, ci) so each (pixel, ky) run of kw*cin values is one contiguous copy
// of the input row. How the GEMM gets the rows of cols, fastest first:
//   - 1x1 stride 1: the input already is the matrix;
//   - kernel taps (3x3 from 128 channels, 64 with bf16 weights, and the few-channel stem):
//     the input is copied once with its zero border, and the microkernel reads each K segment
//     (16+ channels of one tap, or one kernel row of the stem) straight from it
//     (gemm_packed_direct_conv), so no column matrix exists at all;
//   - moderate kh*kw*cin: rows generated inside the GEMM's tasks (implicit GEMM);
//   - otherwise the column matrix is built in scratch first.
//
// The input gradient (transposed convolution) is the reverse: cols = dY * W, then col2im
// gathers the columns back onto the input pixels.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "kernels/gemm/gemm.h"

namespace exot {

struct WinogradConv;   // kernels/conv/winograd.h

struct Conv2dShape {
    int cin, cout, kh, kw, stride, pad;
};

// Output extent along one axis; throws if the kernel does not fit the padded input.
int conv_out_size(int in, int k, int stride, int pad);

// Throws std::invalid_argument("<what>: invalid convolution shape") unless every size is
// positive and the padding non-negative.
void check_conv_shape(const Conv2dShape& s, const char* what);
// The same, then a null weight pointer refused ("<what>: null weights"); returns the GEMM
// depth K = kh * kw * cin.
int64_t checked_conv_k(const Conv2dShape& s, const float* w_oihw, const char* what);

// OIHW weights as the GEMM matrix [cout, kh*kw*cin], columns ordered (ky, kx, ci) like the
// im2col columns, or (ci / cblock, ky, kx, ci % cblock) for a channel block cblock (see
// Im2colGeometry); row o multiplied by scale[o] when scale is given.
std::vector<float> conv_weight_matrix(const Conv2dShape& s, const float* w_oihw, const float* scale_or_null,
                                      int cblock = 0);

// A convolution ready to run: weights reordered to [cout, kh*kw*cin] and packed for the active
// ISA; bias holds the merged bias (empty when there is none).
struct Conv2dLayer {
    Conv2dShape s;
    PackedMatrix w;
    std::vector<float> bias;
    // Set by make_conv2d_onednn_order: the K order's channel block, the K blocks follow oneDNN,
    // and a frozen batch norm applied after the sum (empty: folded into w and bias, or none).
    int cblock = 0;
    bool onednn_blocks = false;
    std::vector<float> bn_scale, bn_shift;
    // 1x1 with bias in oneDNN's order: the bias is the first row of w (K = cin + 1) and every
    // A row starts with a 1, so the bias starts the first block's sum as in oneDNN.
    bool bias_row = false;
    // Set by use_winograd (3x3 stride 1 only): the same convolution in the Winograd domain
    // (winograd.h), which conv2d_nhwc then runs wherever winograd_selected says it pays.
    std::shared_ptr<WinogradConv> winograd;
};

// Attaches F(m,3) Winograd weights to a prepared fp32 3x3 stride-1 layer (no-op for other
// shapes and for layers with fewer than kWinogradMinChannels input or output channels, where
// the transforms cost more than the products they save). Returns whether it did.
constexpr int kWinogradMinChannels = 16;
bool use_winograd(Conv2dLayer& c, int m);
// The planner's choice for one node: Winograd when the layer has it and the map is large
// enough for the tiles to pay (false otherwise: the direct paths below).
bool winograd_selected(const Conv2dLayer& c, int H, int W);
// The multiply-adds conv2d_nhwc computes for an H x W input: the Winograd products where it is
// selected, else the direct count Ho * Wo * cout * kh * kw * cin.
double conv2d_executed_macs(const Conv2dLayer& c, int H, int W);

// w_oihw: [cout, cin, kh, kw]. A folded frozen BatchNorm (y = conv(x) * scale + shift) is
// merged here: W'[o] = W[o] * scale[o], b'[o] = b[o] * scale[o] + shift[o]. Either BN pointer
// may be null (scale 1 / shift 0).
Conv2dLayer make_conv2d(const Conv2dShape& s, const float* w_oihw, const float* bias_or_null,
                        const float* bn_scale_or_null, const float* bn_shift_or_null);

// The same convolution with the rounding of PyTorch's CPU convolutions (oneDNN 2.6, AVX-512,
// as used by torch 1.13 for these shapes), so that its output equals PyTorch's bit for bit
// where PyTorch runs oneDNN (measured: every convolution of the search backbone, and of the
// template backbone up to layer3, whose 8x8 convolutions PyTorch runs through OpenBLAS):
//   - the batch norm is not folded: y = conv * scale + shift, rounded after the product and
//     after the sum as FrozenBatchNorm2d does, then + residual (rounded), then relu;
//   - kxk kernels over cin = 16n sum their products per block of 16 input channels, each
//     block over (ky, kx, ci) from zero, then add the block sums in channel order;
//   - 1x1 kernels sum in channel order, in blocks of oneDNN's reduce blocking for the output
//     size (onednn_1x1_k_block), starting from the bias; the stem (cin = 3) is one sequential sum.
// Why: the seeded transformer amplifies input differences about 40x, so independent fp32
// rounding in the backbone (about 1e-6 relative, as large as PyTorch's own) becomes 1e-4 at
// the box. The cost: the batch norm as a second epilogue step on each finished GEMM tile, and
// smaller K blocks (more passes over C) than the GEMM would choose.
Conv2dLayer make_conv2d_onednn_order(const Conv2dShape& s, const float* w_oihw, const float* bias_or_null,
                                     const float* bn_scale_or_null, const float* bn_shift_or_null);

// oneDNN's reduce (input channel) blocking of its AVX-512 1x1 forward convolution for an
// output of Ho x Wo pixels: the number of channels summed from zero before being added to the
// running sum (jit_avx512_common_1x1 init_conf, for up to 8 threads and batch 1).
int onednn_1x1_k_block(int cin, int cout, int Ho, int Wo);

// Scratch floats conv2d_nhwc needs for an H x W input (0 for 1x1 stride-1 without padding and
// whenever the im2col rows are generated inside the GEMM).
size_t conv2d_scratch_floats(const Conv2dLayer& c, int H, int W);

// Whether conv2d_nhwc may write its output over its residual (residual == out) for an H x W
// input: true when the residual is read in the same store that first writes each output.
bool conv2d_residual_may_be_output(const Conv2dLayer& c, int H, int W);

// in [H, W, cin] -> out [Ho, Wo, cout], zero padding; residual [Ho*Wo, cout] or null is added
// before the relu. Runs on current_pool() (parallel im2col, then the threaded GEMM).
void conv2d_nhwc(const Conv2dLayer& c, const float* in, int H, int W, float* out, const float* residual,
                 bool relu, float* scratch);

// Naive direct convolution (double accumulation) from OIHW weights: the test reference.
void conv2d_reference_nhwc(const Conv2dShape& s, const float* w_oihw, const float* bias_or_null,
                           const float* in, int H, int W, float* out);

// Input gradient of a bias-free convolution: dY [Ho, Wo, cout] -> dX [H, W, cin], the
// transposed convolution with the same weights, each output channel o optionally scaled by
// out_scale[o] (a folded BatchNorm's scale).
struct Conv2dInputGrad {
    Conv2dShape s;
    PackedMatrix wt;   // B = W as [cout, kh*kw*cin] (K = cout)
};

Conv2dInputGrad make_conv2d_input_grad(const Conv2dShape& s, const float* w_oihw, const float* out_scale_or_null);
// H, W: the extent of the convolution's input (and so of dX).
size_t conv2d_input_grad_scratch_floats(const Conv2dInputGrad& g, int H, int W);
// kernels: the set whose gemm_packed computes the product (gemm_kernel_set.h; ours by default).
struct GemmKernelSet;
const GemmKernelSet& our_gemm_kernels();
void conv2d_input_grad_nhwc(const Conv2dInputGrad& g, const float* dy, int H, int W, float* dx, float* scratch,
                            const GemmKernelSet& kernels = our_gemm_kernels());
// Scatter-add over every (output pixel, weight) pair in double: the test reference.
void conv2d_input_grad_reference_nhwc(const Conv2dShape& s, const float* w_oihw, const float* dy, int H, int W,
                                      float* dx);

}  // namespace exot
