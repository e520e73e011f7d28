#include "tracker/model/ood_gradient.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace exot {

OodGradient::OodGradient(const OodHeadWeights& w, const GemmKernelSet& k) : w_(w), kernels_(&k) {
    if (!w.fc1_weight || !w.fc2_weight || !w.h_weight || (w.has_g() && !w.g_weight) ||
        (w.has_reduce && (!w.conv1_oihw || !w.conv2_oihw)))
        throw std::invalid_argument("OodGradient: the head's raw weights are missing");
    const int n = w.in_size, r = w.reduce;
    const int fc1_in = w.has_reduce ? r : w.in_channels;
    // d_in[j] = sum_i d_out[i] W[i][j]: the [out, in] weight itself is the GEMM's B (K = out).
    fc2_t_ = pack_weights_kn(w.fc2_weight, w.mlp2, w.mlp1, w.mlp1);
    fc1_t_ = pack_weights_kn(w.fc1_weight, w.mlp1, fc1_in, fc1_in);
    du_.assign(size_t(w.mlp2), 0.f);
    da_.assign(size_t(w.mlp2), 0.f);
    dr_.assign(size_t(w.mlp1), 0.f);
    dpooled_.assign(size_t(fc1_in), 0.f);
    if (!w.has_reduce) return;
    rh_ = conv_out_size(n, 3, 2, 1);
    rw_ = rh_;
    conv2_t_ = make_conv2d_input_grad({r, r, 3, 3, 1, 1}, w.conv2_oihw, w.bn2.scale.data());
    conv1_t_ = make_conv2d_input_grad({w.in_channels, r, 3, 3, 2, 1}, w.conv1_oihw, w.bn1.scale.data());
    taps_.assign(size_t(9) * r, 0.f);
    da1_.assign(size_t(rh_) * rw_ * r, 0.f);
    scratch_.assign(conv2d_input_grad_scratch_floats(conv1_t_, n, n), 0.f);
}

void OodGradient::input_gradient(OodHead& head, OdinVersion v, float* grad) {
    if (&head.weights() != &w_) throw std::invalid_argument("OodGradient: the head has other weights");
    if (!grad) throw std::invalid_argument("OodGradient: null gradient buffer");
    const OodHeadWeights& w = w_;
    const int r = w.reduce;
    // The cls head has no g: its score is the maximum logit whatever the version (g is refused
    // with it when the config is read).
    if (!w.has_g()) v = OdinVersion::H;

    // d(-S)/dh_i over the maximisers (torch.amax splits the gradient evenly between ties) and d(-S)/dg.
    const float g = head.g();
    float dh = 0, dg = 0;   // d(-S)/dh_i for each maximiser i, and d(-S)/dg
    const float* s = v == OdinVersion::H ? head.h() : head.f();
    float best = s[0];
    for (int i = 1; i < w.classes; ++i) best = std::max(best, s[i]);
    int ties = 0;
    float h_sum = 0;
    for (int i = 0; i < w.classes; ++i)
        if (s[i] == best) {
            ++ties;
            h_sum += head.h()[i];
        }
    switch (v) {
        case OdinVersion::Ori:   // f_i = h_i / g
            dh = -1.0f / (float(ties) * g);
            dg = h_sum / (float(ties) * g * g);
            break;
        case OdinVersion::H:
            dh = -1.0f / float(ties);
            break;
        case OdinVersion::G:
            dg = -1.0f;
            break;
    }
    float* du = du_.data();
    const float* u = head.feat();
    // g = sigmoid(t), t = s_g * (w_g . u + b_g) + c_g.
    if (w.has_g()) {
        const float dlin = dg * g * (1.0f - g) * w.g_bn_scale;
        for (int j = 0; j < w.mlp2; ++j) du[j] = dlin * w.g_weight[j];
    } else {
        std::fill(du, du + w.mlp2, 0.f);
    }
    if (dh != 0) {
        // a = sum over the maximisers i of dh * dh_i/d(what h reads): W_h[i] for a linear h (ori,
        // cls), the normalised class direction for cos (then through n(u) below), and for euc
        // d/du of -mean_j (u_j - W_ij)^2 = -(2/D) (u - W_i).
        float* a = da_.data();
        std::fill(a, a + w.mlp2, 0.f);
        for (int i = 0; i < w.classes; ++i) {
            if (s[i] != best) continue;
            const float* row = w.h_weight + int64_t(i) * w.mlp2;
            switch (w.type) {
                case OodHeadType::Cos: {
                    const float* wn = w.h_weight_norm.data() + int64_t(i) * w.mlp2;
                    for (int j = 0; j < w.mlp2; ++j) a[j] += dh * wn[j];
                    break;
                }
                case OodHeadType::Euc: {
                    const float c = -2.0f * dh / float(w.mlp2);
                    for (int j = 0; j < w.mlp2; ++j) a[j] += c * (u[j] - row[j]);
                    break;
                }
                default:
                    for (int j = 0; j < w.mlp2; ++j) a[j] += dh * row[j];
            }
        }
        if (w.type == OodHeadType::Cos) {
            // n(u) = u / (q + e), q = ||u||: dn/du = I / (q + e) - u u^T / (q (q + e)^2), so
            // du = a / (q + e) - u (u . a) / (q (q + e)^2); at u = 0 the second term is 0 (torch's
            // norm has a zero subgradient there).
            double qq = 0, ua = 0;
            for (int j = 0; j < w.mlp2; ++j) {
                qq += double(u[j]) * u[j];
                ua += double(u[j]) * a[j];
            }
            const double q = std::sqrt(qq), den = q + 1e-4;
            const double c2 = q > 0 ? ua / (q * den * den) : 0.0;
            for (int j = 0; j < w.mlp2; ++j) du[j] += static_cast<float>(a[j] / den - u[j] * c2);
        } else {
            for (int j = 0; j < w.mlp2; ++j) du[j] += a[j];
        }
    }

    // u = relu(z2), z2 = W2 r + b2, r = relu(z1), z1 = W1 pooled + b1.
    const float* z2 = head.fc2_out();
    for (int j = 0; j < w.mlp2; ++j)
        if (!(z2[j] > 0)) du[j] = 0;
    kernels_->gemm_packed(1, du, w.mlp2, fc2_t_, dr_.data(), w.mlp1, GemmEpilogue{});
    const float* z1 = head.fc1_out();
    for (int j = 0; j < w.mlp1; ++j)
        if (!(z1[j] > 0)) dr_[size_t(j)] = 0;
    if (!w.has_reduce) {   // hs: the first linear layer reads the input vector itself
        kernels_->gemm_packed(1, dr_.data(), w.mlp1, fc1_t_, grad, w.in_channels, GemmEpilogue{});
        return;
    }
    kernels_->gemm_packed(1, dr_.data(), w.mlp1, fc1_t_, dpooled_.data(), r, GemmEpilogue{});

    // The pool gives each of the rh*rw pixels of the conv2 output d_pooled / (rh*rw): every im2col
    // row of conv2 gets the same gradient taps = dy * W2 (BN2's scale folded into W2).
    const float inv = 1.0f / float(rh_ * rw_);
    for (int c = 0; c < r; ++c) dpooled_[size_t(c)] *= inv;
    kernels_->gemm_packed(1, dpooled_.data(), r, conv2_t_.wt, taps_.data(), 9 * r, GemmEpilogue{});

    // col2im of those identical rows, then conv1's BN + ReLU: the gradient reaches conv1's output
    // only where it was > 0. Input pixel (iy, ix) was read by output pixel (iy + 1 - ky, ix + 1 - kx).
    const float* a1 = head.conv1_out();
    for (int iy = 0; iy < rh_; ++iy)
        for (int ix = 0; ix < rw_; ++ix) {
            float* d = da1_.data() + (int64_t(iy) * rw_ + ix) * r;
            std::fill(d, d + r, 0.f);
            for (int ky = 0; ky < 3; ++ky) {
                const int oy = iy + 1 - ky;
                if (oy < 0 || oy >= rh_) continue;
                for (int kx = 0; kx < 3; ++kx) {
                    const int ox = ix + 1 - kx;
                    if (ox < 0 || ox >= rw_) continue;
                    const float* t = taps_.data() + (ky * 3 + kx) * r;
                    for (int c = 0; c < r; ++c) d[c] += t[c];
                }
            }
            const float* a = a1 + (int64_t(iy) * rw_ + ix) * r;
            for (int c = 0; c < r; ++c)
                if (!(a[c] > 0)) d[c] = 0;
        }

    // conv1 (stride 2) + BN1: the transposed convolution with BN1's scale folded in.
    conv2d_input_grad_nhwc(conv1_t_, da1_.data(), w.in_size, w.in_size, grad, scratch_.data(), *kernels_);
}

void odin_perturb(const float* x, const float* grad, int pixels, int channels, const float std_rgb[3], float eps,
                  float* x_hat, float* sign_out) {
    if (!x || !grad || !x_hat || !std_rgb) throw std::invalid_argument("odin_perturb: null buffer");
    if (pixels < 0 || channels < 0) throw std::invalid_argument("odin_perturb: negative size");
    for (int64_t p = 0; p < pixels; ++p)
        for (int c = 0; c < channels; ++c) {
            const int64_t i = p * channels + c;
            float s = grad[i] >= 0 ? 1.0f : -1.0f;   // NaN compares false: -1, as torch.ge
            if (c < 3) s = s / std_rgb[c];
            if (sign_out) sign_out[i] = s;
            const float step = eps * s;
            x_hat[i] = x[i] - step;
        }
}

float odin_score(const OodHead& head, OdinVersion v, int* argmax) {
    const int n = head.weights().classes;
    if (v == OdinVersion::G) {
        if (argmax) *argmax = -1;
        return head.g();
    }
    const float* s = v == OdinVersion::H ? head.h() : head.f();
    int best = 0;
    for (int i = 1; i < n; ++i)
        if (s[i] > s[best]) best = i;
    if (argmax) *argmax = best;
    return s[best];
}

}  // namespace exot
