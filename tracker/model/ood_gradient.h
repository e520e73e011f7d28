// The ODIN input perturbation of EXOT: the gradient of the OOD score with respect to the
// head's input feature, derived by hand through the head's layers (no autograd), and the
// upstream signed step along it.
//
// With u the MLP output (after its ReLU), h = W_h u + b_h, g = sigmoid(t), t = s_g (w_g . u + b_g) + c_g
// and f = h / g, the score S is max_i f_i (version ori), max_i h_i (h) or g (g). Then
//   dS/du = sum over the maximisers i of (dS/dh_i) W_h[i] + dS/dg * g (1 - g) s_g * w_g
// (ori: dS/dh_i = 1/(k g), dS/dg = -sum_i h_i / (k g^2) over the k tied maximisers, as torch.amax
// shares its gradient), and the rest is the chain rule back through the ReLUs (gradient only where
// the ReLU's input is > 0), the two linear layers (W^T), the global average pool, conv2 + BN and
// conv1 + BN (transposed convolutions with the BN scales folded into the weights).
//
// The heads differ only in dS/du: ori and cls (no g; S = max logit) through W_h, cos through the
// feature normalisation n(u) = u / (||u|| + 1e-4) (the class directions n(W_h[i]) are constants),
// euc through -mean_j (u_j - W_ij)^2. Without the reduce convolutions (hs) the first linear
// layer's transpose gives the gradient of the input vector itself.
//
// The average pool hands every pixel of the reduce map the same gradient, so conv2's transposed
// convolution collapses to one vector-matrix product (the gradient of each im2col row) whose
// taps are then summed per pixel: conv2 costs nothing next to conv1's transposed convolution.
#pragma once

#include <vector>

#include "kernels/conv/conv2d.h"
#include "kernels/conv/gemm_kernel_set.h"
#include "kernels/gemm/gemm.h"
#include "tracker/model/model_config.h"
#include "tracker/model/ood_head.h"

namespace exot {

class OodGradient {
public:
    // Packs what the backward needs from the head's weights; `w` must outlive this object.
    // k: the GEMM-based kernels of its products (graph_ops.h).
    explicit OodGradient(const OodHeadWeights& w, const GemmKernelSet& k = our_gemm_kernels());

    // After head.forward(x) on a head with the same weights: grad = d(-S)/dx in the input's layout,
    // channel-last [in_size, in_size, in_channels] or [in_channels] for hs (the gradient of
    // upstream's loss -S). Allocates nothing.
    void input_gradient(OodHead& head, OdinVersion v, float* grad);

private:
    const OodHeadWeights& w_;
    const GemmKernelSet* kernels_;
    int rh_ = 0, rw_ = 0;              // extent of the reduce map (conv1's output)
    PackedMatrix fc2_t_, fc1_t_;       // B = W [out, in]: d_in = d_out * W
    Conv2dInputGrad conv2_t_, conv1_t_;
    std::vector<float> du_, da_, dr_, dpooled_, taps_, da1_, scratch_;
};

// The upstream perturbation step over [pixels, channels] (channel-last):
//   s = +1 where grad >= 0 else -1;  s /= std_rgb[c] for channels c = 0, 1, 2 only
//   x_hat = x - eps * s
// (dividing feature channels 0..2 by the image std is an upstream quirk, kept for parity).
// sign_out (may be null) receives s after the division. x_hat may alias x.
void odin_perturb(const float* x, const float* grad, int pixels, int channels, const float std_rgb[3], float eps,
                  float* x_hat, float* sign_out);

// The score S of a head's last forward for an ODIN version; *argmax (may be null) receives the
// maximising class (the first one: of f for ori, of h for h; -1 for g, which has no classes).
float odin_score(const OodHead& head, OdinVersion v, int* argmax);

// The ODIN step's tensors of the last frame, channel-last [in_size * in_size, in_channels], and
// the head run on x_hat (its h, g, f are h', g', f'); null when no step ran.
struct OdinStepView {
    const float* grad = nullptr;
    const float* sign = nullptr;
    const float* x_hat = nullptr;
    const OodHead* perturbed = nullptr;
};

}  // namespace exot
