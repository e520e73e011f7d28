#include "tracker/model/graph_ops.h"

#include <algorithm>

#include "engine/thread_pool.h"
#include "kernels/ops/elementwise.h"
#include "kernels/ops/layer_norm.h"

namespace exot {

FeatureMap add_conv(Graph& g, const GemmKernelSet& k, const std::string& name, const Conv2dLayer& conv, const FeatureMap& in, bool relu,
                    ValueId residual) {
    const Conv2dShape& s = conv.s;
    FeatureMap out;
    out.h = conv_out_size(in.h, s.kh, s.stride, s.pad);
    out.w = conv_out_size(in.w, s.kw, s.stride, s.pad);
    out.c = s.cout;
    out.id = g.value(name, Shape{out.h, out.w, out.c});
    const size_t scratch_floats = conv2d_scratch_floats(conv, in.h, in.w);
    const ValueId scratch = scratch_floats ? g.value(name + ".scratch", Shape{static_cast<int64_t>(scratch_floats)}) : -1;
    std::vector<ValueId> inputs{in.id};
    if (residual >= 0) inputs.push_back(residual);
    std::vector<ValueId> outputs{out.id};
    if (scratch >= 0) outputs.push_back(scratch);
    // The residual (a block's input or its downsampled copy) is dead after this node: writing
    // the output over it saves a buffer's worth of memory traffic in the memory-bound 1x1s.
    if (residual >= 0 && k.conv2d_residual_may_be_output(conv, in.h, in.w)) g.reuse_buffer(out.id, residual);
    const double macs = double(out.h) * out.w * s.cout * s.cin * s.kh * s.kw;
    const Conv2dLayer* c = &conv;
    const FeatureMap src = in;
    const ValueId o = out.id;
    Graph* gp = &g;
    const auto conv2d = k.conv2d;
    // A substitute kernel set (the OpenBLAS baseline) runs its own convolution, never Winograd.
    const bool winograd = conv2d == our_gemm_kernels().conv2d && winograd_selected(conv, in.h, in.w);
    g.add_node(name, winograd ? "winograd conv" : "conv", inputs, outputs, macs, [=] {
        conv2d(*c, gp->data(src.id), src.h, src.w, gp->data(o), residual >= 0 ? gp->data(residual) : nullptr,
                    relu, scratch >= 0 ? gp->data(scratch) : nullptr);
    });
    if (winograd) g.set_executed_macs(conv2d_executed_macs(conv, in.h, in.w));
    return out;
}

namespace {

bool plain_pointwise(const Conv2dLayer& c) {
    const Conv2dShape& s = c.s;
    return s.kh == 1 && s.kw == 1 && s.stride == 1 && s.pad == 0 && c.w.int8() && !c.bias_row && !c.winograd;
}

}  // namespace

bool pointwise_pair_fusable(const GemmKernelSet& k, const Conv2dLayer& a, const Conv2dLayer& b, const FeatureMap& in) {
    // Our kernels only (a substitute set runs its own convolutions), and a's output over its
    // residual as add_conv would place it.
    return k.conv2d == our_gemm_kernels().conv2d && plain_pointwise(a) && plain_pointwise(b) && a.s.cout == b.s.cin &&
           conv2d_residual_may_be_output(a, in.h, in.w);
}

FeatureMapPair add_pointwise_pair(Graph& g, const std::string& name, const Conv2dLayer& conv_a, const FeatureMap& in,
                                  ValueId residual, const std::string& name_b, const Conv2dLayer& conv_b) {
    FeatureMapPair out;
    out.a = {g.value(name, Shape{in.h, in.w, conv_a.s.cout}), in.h, in.w, conv_a.s.cout};
    out.b = {g.value(name_b, Shape{in.h, in.w, conv_b.s.cout}), in.h, in.w, conv_b.s.cout};
    g.reuse_buffer(out.a.id, residual);
    const int64_t pixels = int64_t(in.h) * in.w;
    const double macs = double(pixels) * conv_a.s.cout * (double(conv_a.s.cin) + double(conv_b.s.cout));
    // About 128 KB of a's rows per block (whole tiles of the AVX-512 kernel's 14 rows).
    const int64_t block = std::max<int64_t>(14, 32768 / conv_a.s.cout / 14 * 14);
    const Conv2dLayer* ca = &conv_a;
    const Conv2dLayer* cb = &conv_b;
    const ValueId x = in.id, a = out.a.id, b = out.b.id;
    Graph* gp = &g;
    g.add_node(name + "+" + name_b.substr(name_b.find('.') + 1), "conv", {x, residual}, {a, b}, macs, [=] {
        const float* src = gp->data(x);
        const float* res = gp->data(residual);
        float* oa = gp->data(a);
        float* ob = gp->data(b);
        const int ca_in = ca->s.cin, ca_out = ca->s.cout, cb_out = cb->s.cout;
        current_pool().parallel_for((pixels + block - 1) / block, [&](int64_t t, int) {
            const int64_t p0 = t * block;
            const int rows = static_cast<int>(std::min(block, pixels - p0));
            // A block of pixels is a 1 x rows map to a 1x1 convolution; inside a pool task the
            // kernels run on this thread only.
            conv2d_nhwc(*ca, src + p0 * ca_in, 1, rows, oa + p0 * ca_out, res + p0 * ca_out, true, nullptr);
            conv2d_nhwc(*cb, oa + p0 * ca_out, 1, rows, ob + p0 * cb_out, nullptr, true, nullptr);
        });
    });
    return out;
}

ValueId add_linear(Graph& g, const GemmKernelSet& k, const std::string& name, const PackedMatrix& w, const float* bias, ValueId in,
                   int64_t rows, int64_t lda, int64_t in_row_offset, bool relu, ValueId residual) {
    const int64_t N = w.n(), K = w.k();
    if (lda < 0) lda = K;
    const ValueId out = g.value(name, Shape{rows, N});
    std::vector<ValueId> inputs{in};
    if (residual >= 0) inputs.push_back(residual);
    const PackedMatrix* W = &w;
    Graph* gp = &g;
    const auto gemm_packed = k.gemm_packed;
    g.add_node(name, "gemm", inputs, {out}, double(rows) * N * K, [=] {
        GemmEpilogue ep;
        ep.bias = bias;
        ep.relu = relu;
        if (residual >= 0) {
            ep.residual = gp->data(residual);
            ep.ldr = N;
            // x + linear(x) as PyTorch rounds it: the residual joins the finished product.
            ep.residual_after_sum = true;
        }
        gemm_packed(rows, gp->data(in) + in_row_offset * lda, lda, *W, gp->data(out), N, ep);
    });
    return out;
}

ValueId add_sum(Graph& g, const std::string& name, ValueId a, ValueId b) {
    const ValueId out = g.value(name, g.shape(a));
    const int64_t n = g.shape(a).numel();
    Graph* gp = &g;
    g.add_node(name, "add", {a, b}, {out}, 0, [=] { add(gp->data(a), gp->data(b), gp->data(out), n); });
    return out;
}

ValueId add_layer_norm(Graph& g, const std::string& name, ValueId x, const float* gamma, const float* beta,
                       float eps) {
    const Shape s = g.shape(x);  // a copy: g.value() may reallocate the graph's value table
    const ValueId out = g.value(name, s);
    const int64_t rows = s[0], C = s.numel() / s[0];
    Graph* gp = &g;
    g.add_node(name, "layer_norm", {x}, {out}, 0,
               [=] { layer_norm(rows, C, gp->data(x), nullptr, gamma, beta, eps, gp->data(out)); });
    return out;
}

}  // namespace exot
