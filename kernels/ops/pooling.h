// Pooling over NHWC (N = 1) feature maps.
#pragma once

namespace exot {

// Output size of torch.nn.MaxPool2d along one axis (dilation 1, floor mode):
// (in + 2*pad - k) / stride + 1. Throws std::invalid_argument on a bad configuration,
// including pad > k/2, which PyTorch rejects too.
int max_pool2d_output_size(int in, int k, int stride, int pad);

// torch.nn.MaxPool2d(k, stride, pad) on in[H, W, C]: padding counts as -inf, the output is
// [OH, OW, C] with OH/OW from max_pool2d_output_size. Output rows spread over current_pool().
void max_pool2d_nhwc(const float* in, int H, int W, int C, int k, int stride, int pad, float* out);
void max_pool2d_nhwc_reference(const float* in, int H, int W, int C, int k, int stride, int pad, float* out);

// Mean over all H*W pixels per channel: out[C] (adaptive average pool to 1x1).
void global_avg_pool_nhwc(const float* in, int H, int W, int C, float* out);
// Plain version with double sums.
void global_avg_pool_nhwc_reference(const float* in, int H, int W, int C, float* out);

}  // namespace exot
