#include "tracker/model/ood_head.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "kernels/ops/elementwise.h"
#include "kernels/ops/pooling.h"
#include "weights_format/weights_file.h"

namespace exot {

OodHeadWeights make_ood_head_weights(OodHeadParams p, LayerStore& st) {
    if (p.in_size <= 0 || p.in_channels <= 0 || p.reduce <= 0 || p.mlp1 <= 0 || p.mlp2 <= 0 || p.classes <= 0)
        throw std::invalid_argument("OOD head: every size must be positive");
    for (const float* q : {p.conv1_oihw, p.conv2_oihw, p.fc1_weight, p.fc1_bias, p.fc2_weight, p.fc2_bias,
                           p.h_weight, p.h_bias, p.g_weight})
        if (!q) throw std::invalid_argument("OOD head: a parameter is missing");
    for (const FoldedBatchNorm* bn : {&p.bn1, &p.bn2})
        if (bn->scale.size() != size_t(p.reduce) || bn->shift.size() != size_t(p.reduce))
            throw std::invalid_argument("OOD head: batch norm size differs from the reduce width");
    OodHeadWeights w;
    w.in_size = p.in_size;
    w.in_channels = p.in_channels;
    w.reduce = p.reduce;
    w.mlp1 = p.mlp1;
    w.mlp2 = p.mlp2;
    w.classes = p.classes;
    const int c = w.in_channels, r = w.reduce;
    w.bn1 = std::move(p.bn1);
    w.bn2 = std::move(p.bn2);
    w.conv1_oihw = p.conv1_oihw;
    w.conv2_oihw = p.conv2_oihw;
    w.conv1 = st.add(make_conv2d({c, r, 3, 3, 2, 1}, w.conv1_oihw, nullptr, w.bn1.scale.data(), w.bn1.shift.data()));
    w.conv2 = st.add(make_conv2d({r, r, 3, 3, 1, 1}, w.conv2_oihw, nullptr, w.bn2.scale.data(), w.bn2.shift.data()));
    w.fc1_weight = p.fc1_weight;
    w.fc1 = st.add(pack_weights(w.fc1_weight, w.mlp1, r, r));
    w.fc1_bias = p.fc1_bias;
    w.fc2_weight = p.fc2_weight;
    w.fc2 = st.add(pack_weights(w.fc2_weight, w.mlp2, w.mlp1, w.mlp1));
    w.fc2_bias = p.fc2_bias;
    w.h_weight = p.h_weight;
    w.h = st.add(pack_weights(w.h_weight, w.classes, w.mlp2, w.mlp2));
    w.h_bias = p.h_bias;
    w.g_weight = p.g_weight;
    w.g_bias = p.g_bias;
    w.g_bn_scale = p.g_bn_scale;
    w.g_bn_shift = p.g_bn_shift;
    return w;
}

OodHeadWeights load_ood_head(const WeightsFile& f, const ExotConfig& cfg, LayerStore& st) {
    OodHeadParams p;
    p.in_size = cfg.search_feat();
    p.in_channels = cfg.hidden_dim;
    p.reduce = cfg.ood_reduce_dim;
    p.mlp1 = cfg.ood_mlp_dims[0];
    p.mlp2 = cfg.ood_mlp_dims[1];
    p.classes = cfg.ood_classes;
    const int64_t c = p.in_channels, r = p.reduce;
    p.bn1 = fold_batch_norm(f, "odin_cls.reduceNet.2");
    p.bn2 = fold_batch_norm(f, "odin_cls.reduceNet.5");
    p.conv1_oihw = tensor_f32(f, "odin_cls.reduceNet.1.weight", r * c * 9);
    p.conv2_oihw = tensor_f32(f, "odin_cls.reduceNet.4.weight", r * r * 9);
    p.fc1_weight = tensor_f32(f, "odin_cls.layers.0.weight", int64_t(p.mlp1) * r);
    p.fc1_bias = tensor_f32(f, "odin_cls.layers.0.bias", p.mlp1);
    p.fc2_weight = tensor_f32(f, "odin_cls.layers.1.weight", int64_t(p.mlp2) * p.mlp1);
    p.fc2_bias = tensor_f32(f, "odin_cls.layers.1.bias", p.mlp2);
    p.h_weight = tensor_f32(f, "odin_cls.h.weight", int64_t(p.classes) * p.mlp2);
    p.h_bias = tensor_f32(f, "odin_cls.h.bias", p.classes);
    p.g_weight = tensor_f32(f, "odin_cls.g.0.weight", p.mlp2);
    p.g_bias = tensor_f32(f, "odin_cls.g.0.bias", 1)[0];
    const FoldedBatchNorm gbn = fold_batch_norm(f, "odin_cls.g.1");
    p.g_bn_scale = gbn.scale[0];
    p.g_bn_shift = gbn.shift[0];
    return make_ood_head_weights(std::move(p), st);
}

OodHead::OodHead(const OodHeadWeights& w, const GemmKernelSet& k) : w_(w) {
    Graph& g = graph_;
    const int n = w.in_size;
    input_.assign(static_cast<size_t>(n) * n * w.in_channels, 0.0f);
    h_.assign(static_cast<size_t>(w.classes), 0.0f);
    f_.assign(h_.size(), 0.0f);
    const FeatureMap x{g.external("odin_batch_feat", Shape{n, n, w.in_channels}, input_.data()), n, n, w.in_channels};
    // conv1 + BN without the ReLU, so the backward can read its sign; the ReLU is its own node.
    const FeatureMap a1 = add_conv(g, k, "odin.conv1", *w.conv1, x, false);
    a1_ = a1.id;
    FeatureMap r1 = a1;
    r1.id = g.value("odin.relu1", g.shape(a1.id));
    Graph* gp = &g;
    const int64_t a1n = g.shape(a1.id).numel();
    g.add_node("odin.relu1", "relu", {a1.id}, {r1.id}, 0, [=] { relu(gp->data(a1.id), gp->data(r1.id), a1n); });
    const FeatureMap a2 = add_conv(g, k, "odin_reduce", *w.conv2, r1, false);
    a2_ = a2.id;
    pooled_ = g.value("odin_pooled", Shape{w.reduce});
    const ValueId pooled = pooled_;
    g.add_node("odin.avgpool", "pool", {a2.id}, {pooled}, 0,
               [=] { global_avg_pool_nhwc(gp->data(a2.id), a2.h, a2.w, a2.c, gp->data(pooled)); });
    z1_ = add_linear(g, k, "odin.fc0", *w.fc1, w.fc1_bias, pooled_, 1);
    const ValueId r_1 = g.value("odin.fc0_relu", Shape{w.mlp1});
    const ValueId z1 = z1_;
    g.add_node("odin.fc0_relu", "relu", {z1}, {r_1}, 0, [=] { relu(gp->data(z1), gp->data(r_1), w.mlp1); });
    z2_ = add_linear(g, k, "odin_fc1", *w.fc2, w.fc2_bias, r_1, 1);
    const ValueId u = g.value("odin.fc1_relu", Shape{w.mlp2});
    const ValueId z2 = z2_;
    g.add_node("odin.fc1_relu", "relu", {z2}, {u}, 0, [=] { relu(gp->data(z2), gp->data(u), w.mlp2); });
    const ValueId hv = g.external("odin_h", Shape{w.classes}, h_.data());
    const PackedMatrix* H = w.h;
    const float* hb = w.h_bias;
    const auto gemm_packed = k.gemm_packed;
    g.add_node("odin.h", "gemm", {u}, {hv}, double(w.classes) * w.mlp2, [=] {
        GemmEpilogue ep;
        ep.bias = hb;
        gemm_packed(1, gp->data(u), w.mlp2, *H, gp->data(hv), w.classes, ep);
    });
    const ValueId fv = g.external("odin_f", Shape{w.classes}, f_.data());
    g.add_node("odin.g_and_f", "head", {u, hv}, {fv}, double(w.mlp2), [this, gp, u, hv, fv] {
        const OodHeadWeights& W = w_;
        const float* uu = gp->data(u);
        double acc = 0;  // a 256-long dot product: double keeps it independent of summation order
        for (int i = 0; i < W.mlp2; ++i) acc += double(W.g_weight[i]) * uu[i];
        const float lin = static_cast<float>(acc) + W.g_bias;
        g_logit_ = lin * W.g_bn_scale + W.g_bn_shift;
        g_ = 1.0f / (1.0f + std::exp(-g_logit_));
        const float* hh = gp->data(hv);
        float* ff = gp->data(fv);
        for (int i = 0; i < W.classes; ++i) ff[i] = hh[i] / g_;
    });
    g.keep(a1_);
    g.keep(a2_);
    g.keep(pooled_);
    g.keep(z1_);
    g.keep(z2_);
    g.plan();
}

void OodHead::forward(const float* x) {
    if (x != input_.data()) std::copy(x, x + input_.size(), input_.begin());
    graph_.run();
}

}  // namespace exot
