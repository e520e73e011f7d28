// Input gradient of a convolution: dcols[Ho*Wo, kh*kw*cin] = dY[Ho*Wo, cout] * W[cout, kh*kw*cin]
// (one GEMM against the weights packed as B = W), then col2im sums each column entry back
// onto the input pixel im2col would have read it from.
#include <stdexcept>
#include <vector>

#include "kernels/conv/conv2d.h"
#include "kernels/conv/gemm_kernel_set.h"
#include "kernels/conv/im2col.h"

namespace exot {

namespace {

Im2colGeometry grad_geometry(const Conv2dShape& s, int H, int W) {
    return Im2colGeometry{H, W, s.cin, s.kh, s.kw, s.stride, s.pad,
                          conv_out_size(H, s.kh, s.stride, s.pad), conv_out_size(W, s.kw, s.stride, s.pad)};
}

}  // namespace

Conv2dInputGrad make_conv2d_input_grad(const Conv2dShape& s, const float* w_oihw, const float* out_scale_or_null) {
    const int64_t K = checked_conv_k(s, w_oihw, "make_conv2d_input_grad");
    const std::vector<float> m = conv_weight_matrix(s, w_oihw, out_scale_or_null);
    Conv2dInputGrad g;
    g.s = s;
    g.wt = pack_weights_kn(m.data(), s.cout, K, K);
    return g;
}

size_t conv2d_input_grad_scratch_floats(const Conv2dInputGrad& g, int H, int W) {
    const Im2colGeometry geo = grad_geometry(g.s, H, W);
    return static_cast<size_t>(geo.Ho) * geo.Wo * static_cast<size_t>(geo.cols());
}

void conv2d_input_grad_nhwc(const Conv2dInputGrad& g, const float* dy, int H, int W, float* dx, float* scratch,
                            const GemmKernelSet& kernels) {
    if (g.wt.empty()) throw std::invalid_argument("conv2d_input_grad_nhwc: not initialised");
    if (!dy || !dx || !scratch) throw std::invalid_argument("conv2d_input_grad_nhwc: null buffer");
    const Im2colGeometry geo = grad_geometry(g.s, H, W);
    const int64_t M = static_cast<int64_t>(geo.Ho) * geo.Wo;
    kernels.gemm_packed(M, dy, g.s.cout, g.wt, scratch, geo.cols(), GemmEpilogue{});
    col2im_nhwc(geo, scratch, dx);
}

void conv2d_input_grad_reference_nhwc(const Conv2dShape& s, const float* w_oihw, const float* dy, int H, int W,
                                      float* dx) {
    const int Ho = conv_out_size(H, s.kh, s.stride, s.pad), Wo = conv_out_size(W, s.kw, s.stride, s.pad);
    std::vector<double> acc(static_cast<size_t>(H) * W * s.cin, 0.0);
    for (int oy = 0; oy < Ho; ++oy)
        for (int ox = 0; ox < Wo; ++ox)
            for (int o = 0; o < s.cout; ++o) {
                const double g = dy[(static_cast<int64_t>(oy) * Wo + ox) * s.cout + o];
                for (int ky = 0; ky < s.kh; ++ky) {
                    const int iy = oy * s.stride - s.pad + ky;
                    if (iy < 0 || iy >= H) continue;
                    for (int kx = 0; kx < s.kw; ++kx) {
                        const int ix = ox * s.stride - s.pad + kx;
                        if (ix < 0 || ix >= W) continue;
                        double* d = acc.data() + (static_cast<int64_t>(iy) * W + ix) * s.cin;
                        for (int ci = 0; ci < s.cin; ++ci)
                            d[ci] += g * w_oihw[((static_cast<int64_t>(o) * s.cin + ci) * s.kh + ky) * s.kw + kx];
                    }
                }
            }
    for (size_t i = 0; i < acc.size(); ++i) dx[i] = static_cast<float>(acc[i]);
}

}  // namespace exot
