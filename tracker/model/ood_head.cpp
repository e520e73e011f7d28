#include "tracker/model/ood_head.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "kernels/conv/conv2d_int8.h"
#include "kernels/gemm/gemm_int8.h"
#include "kernels/ops/elementwise.h"
#include "kernels/ops/pooling.h"
#include "tracker/model/param_spec.h"
#include "weights_format/weights_file.h"

namespace exot {

OodHeadWeights make_ood_head_weights(OodHeadParams p, LayerStore& st) {
    if (p.in_channels <= 0 || p.mlp1 <= 0 || p.mlp2 <= 0 || p.classes <= 0 ||
        (p.has_reduce && (p.in_size <= 0 || p.reduce <= 0)))
        throw std::invalid_argument("OOD head: every size must be positive");
    if (!p.has_reduce && p.type != OodHeadType::Ori)
        throw std::invalid_argument("OOD head: only the ori head runs without the reduce convolutions");
    for (const float* q : {p.fc1_weight, p.fc1_bias, p.fc2_weight, p.fc2_bias, p.h_weight, p.h_bias})
        if (!q) throw std::invalid_argument("OOD head: a parameter is missing");
    if (p.type != OodHeadType::Cls && !p.g_weight) throw std::invalid_argument("OOD head: a parameter is missing");
    if (p.has_reduce) {
        if (!p.conv1_oihw || !p.conv2_oihw) throw std::invalid_argument("OOD head: a parameter is missing");
        for (const FoldedBatchNorm* bn : {&p.bn1, &p.bn2})
            if (bn->scale.size() != size_t(p.reduce) || bn->shift.size() != size_t(p.reduce))
                throw std::invalid_argument("OOD head: batch norm size differs from the reduce width");
    }
    OodHeadWeights w;
    w.type = p.type;
    w.has_reduce = p.has_reduce;
    w.in_size = p.has_reduce ? p.in_size : 1;
    w.in_channels = p.in_channels;
    w.reduce = p.has_reduce ? p.reduce : 0;
    w.mlp1 = p.mlp1;
    w.mlp2 = p.mlp2;
    w.classes = p.classes;
    const int c = w.in_channels, r = w.reduce;
    if (w.has_reduce) {
        w.bn1 = std::move(p.bn1);
        w.bn2 = std::move(p.bn2);
        w.conv1_oihw = p.conv1_oihw;
        w.conv2_oihw = p.conv2_oihw;
        w.conv1 = st.add(make_conv2d({c, r, 3, 3, 2, 1}, w.conv1_oihw, nullptr, w.bn1.scale.data(), w.bn1.shift.data()));
        w.conv2 = st.add(make_conv2d({r, r, 3, 3, 1, 1}, w.conv2_oihw, nullptr, w.bn2.scale.data(), w.bn2.shift.data()));
    }
    const int fc1_in = w.has_reduce ? r : c;
    w.fc1_weight = p.fc1_weight;
    w.fc1 = st.add(pack_weights(w.fc1_weight, w.mlp1, fc1_in, fc1_in));
    w.fc1_bias = p.fc1_bias;
    w.fc2_weight = p.fc2_weight;
    w.fc2 = st.add(pack_weights(w.fc2_weight, w.mlp2, w.mlp1, w.mlp1));
    w.fc2_bias = p.fc2_bias;
    w.h_weight = p.h_weight;
    w.h_bias = p.h_bias;
    if (w.type == OodHeadType::Ori || w.type == OodHeadType::Cls) w.h = st.add(pack_weights(w.h_weight, w.classes, w.mlp2, w.mlp2));
    if (w.type == OodHeadType::Cos) {
        // The class directions do not depend on the input: normalised once, in fp32 (the cos and euc
        // heads read h_weight directly, so they stay fp32 in a bf16 model).
        w.h_weight_norm.resize(size_t(w.classes) * w.mlp2);
        for (int k = 0; k < w.classes; ++k) {
            const float* row = w.h_weight + int64_t(k) * w.mlp2;
            double ss = 0;
            for (int j = 0; j < w.mlp2; ++j) ss += double(row[j]) * row[j];
            const float den = static_cast<float>(std::sqrt(ss)) + 1e-4f;
            for (int j = 0; j < w.mlp2; ++j) w.h_weight_norm[size_t(k) * w.mlp2 + j] = row[j] / den;
        }
    }
    w.g_weight = p.g_weight;
    w.g_bias = p.g_bias;
    w.g_bn_scale = p.g_bn_scale;
    w.g_bn_shift = p.g_bn_shift;
    return w;
}

OodHeadWeights load_ood_head(const WeightsFile& f, const ExotConfig& cfg, LayerStore& st) {
    OodHeadParams p;
    p.type = cfg.ood_type;
    p.has_reduce = cfg.ood_has_reduce();
    p.in_size = cfg.search_feat();
    p.in_channels = cfg.hidden_dim;
    p.reduce = cfg.ood_reduce_dim;
    p.mlp1 = cfg.ood_mlp_dims[0];
    p.mlp2 = cfg.ood_mlp_dims[1];
    p.classes = cfg.ood_classes;
    const int64_t c = p.in_channels, r = p.reduce;
    const std::string pre = ood_param_prefix(cfg);
    if (p.has_reduce) {
        p.bn1 = fold_batch_norm(f, pre + "reduceNet.2");
        p.bn2 = fold_batch_norm(f, pre + "reduceNet.5");
        p.conv1_oihw = tensor_f32(f, pre + "reduceNet.1.weight", r * c * 9);
        p.conv2_oihw = tensor_f32(f, pre + "reduceNet.4.weight", r * r * 9);
    }
    p.fc1_weight = tensor_f32(f, pre + "layers.0.weight", int64_t(p.mlp1) * (p.has_reduce ? r : c));
    p.fc1_bias = tensor_f32(f, pre + "layers.0.bias", p.mlp1);
    p.fc2_weight = tensor_f32(f, pre + "layers.1.weight", int64_t(p.mlp2) * p.mlp1);
    p.fc2_bias = tensor_f32(f, pre + "layers.1.bias", p.mlp2);
    const std::string h = p.type == OodHeadType::Cls ? pre + "layers.2" : pre + "h";
    p.h_weight = tensor_f32(f, h + ".weight", int64_t(p.classes) * p.mlp2);
    p.h_bias = tensor_f32(f, h + ".bias", p.classes);
    if (p.type != OodHeadType::Cls) {
        p.g_weight = tensor_f32(f, pre + "g.0.weight", p.mlp2);
        p.g_bias = tensor_f32(f, pre + "g.0.bias", 1)[0];
        const FoldedBatchNorm gbn = fold_batch_norm(f, pre + "g.1");
        p.g_bn_scale = gbn.scale[0];
        p.g_bn_shift = gbn.shift[0];
    }
    return make_ood_head_weights(std::move(p), st);
}

void convert_ood_head_convs_to_int8(OodHeadWeights& w) {
    // 7-bit weights (the AVX2 level) put the fixture's scores 3.9% from fp32 with these in int8:
    // that level keeps them fp32.
    if (int8_weight_qmax(int8_kernel_level()) < 127) return;
    if (w.conv1) convert_to_int8(*w.conv1);
    if (w.conv2) convert_to_int8(*w.conv2);
}

OodHead::OodHead(const OodHeadWeights& w, const GemmKernelSet& k) : w_(w) {
    Graph& g = graph_;
    Graph* gp = &g;
    const int n = w.in_size;
    input_.assign(size_t(w.input_count()), 0.0f);
    h_.assign(static_cast<size_t>(w.classes), 0.0f);
    f_.assign(h_.size(), 0.0f);
    feat_norm_.assign(size_t(w.mlp2), 0.0f);
    ValueId mlp_in = -1;
    if (w.has_reduce) {
        const FeatureMap x{g.external("odin_batch_feat", Shape{n, n, w.in_channels}, input_.data()), n, n, w.in_channels};
        // conv1 + BN without the ReLU, so the backward can read its sign; the ReLU is its own node.
        const FeatureMap a1 = add_conv(g, k, "odin.conv1", *w.conv1, x, false);
        a1_ = a1.id;
        FeatureMap r1 = a1;
        r1.id = g.value("odin.relu1", g.shape(a1.id));
        const int64_t a1n = g.shape(a1.id).numel();
        g.add_node("odin.relu1", "relu", {a1.id}, {r1.id}, 0, [=] { relu(gp->data(a1.id), gp->data(r1.id), a1n); });
        const FeatureMap a2 = add_conv(g, k, "odin_reduce", *w.conv2, r1, false);
        a2_ = a2.id;
        pooled_ = g.value("odin_pooled", Shape{w.reduce});
        const ValueId pooled = pooled_;
        g.add_node("odin.avgpool", "pool", {a2.id}, {pooled}, 0,
                   [=] { global_avg_pool_nhwc(gp->data(a2.id), a2.h, a2.w, a2.c, gp->data(pooled)); });
        mlp_in = pooled_;
    } else {
        mlp_in = g.external("odin_batch_feat", Shape{w.in_channels}, input_.data());
    }
    z1_ = add_linear(g, k, "odin_fc0", *w.fc1, w.fc1_bias, mlp_in, 1);
    const ValueId r_1 = g.value("odin.fc0_relu", Shape{w.mlp1});
    const ValueId z1 = z1_;
    g.add_node("odin.fc0_relu", "relu", {z1}, {r_1}, 0, [=] { relu(gp->data(z1), gp->data(r_1), w.mlp1); });
    z2_ = add_linear(g, k, "odin_fc1", *w.fc2, w.fc2_bias, r_1, 1);
    u_ = g.value("odin_feat", Shape{w.mlp2});
    const ValueId u = u_, z2 = z2_;
    g.add_node("odin.fc1_relu", "relu", {z2}, {u}, 0, [=] { relu(gp->data(z2), gp->data(u), w.mlp2); });
    const ValueId hv = g.external("odin_h", Shape{w.classes}, h_.data());
    if (w.type == OodHeadType::Ori || w.type == OodHeadType::Cls) {
        const PackedMatrix* H = w.h;
        const float* hb = w.h_bias;
        const auto gemm_packed = k.gemm_packed;
        g.add_node("odin.h", "gemm", {u}, {hv}, double(w.classes) * w.mlp2, [=] {
            GemmEpilogue ep;
            ep.bias = hb;
            gemm_packed(1, gp->data(u), w.mlp2, *H, gp->data(hv), w.classes, ep);
        });
    } else if (w.type == OodHeadType::Cos) {
        g.add_node("odin.h_cos", "head", {u}, {hv}, double(w.classes) * w.mlp2, [this, gp, u, hv] {
            const OodHeadWeights& W = w_;
            const float* uu = gp->data(u);
            double ss = 0;
            for (int j = 0; j < W.mlp2; ++j) ss += double(uu[j]) * uu[j];
            const float den = static_cast<float>(std::sqrt(ss)) + 1e-4f;
            for (int j = 0; j < W.mlp2; ++j) feat_norm_[size_t(j)] = uu[j] / den;
            float* hh = gp->data(hv);
            for (int kk = 0; kk < W.classes; ++kk) {
                const float* wn = W.h_weight_norm.data() + size_t(kk) * W.mlp2;
                double acc = 0;
                for (int j = 0; j < W.mlp2; ++j) acc += double(feat_norm_[size_t(j)]) * wn[j];
                hh[kk] = static_cast<float>(acc);
            }
        });
    } else {   // Euc
        g.add_node("odin.h_euc", "head", {u}, {hv}, double(w.classes) * w.mlp2, [this, gp, u, hv] {
            const OodHeadWeights& W = w_;
            const float* uu = gp->data(u);
            float* hh = gp->data(hv);
            for (int kk = 0; kk < W.classes; ++kk) {
                const float* row = W.h_weight + int64_t(kk) * W.mlp2;
                double acc = 0;
                for (int j = 0; j < W.mlp2; ++j) {
                    const double e = double(uu[j]) - row[j];
                    acc += e * e;
                }
                hh[kk] = static_cast<float>(-acc / W.mlp2);
            }
        });
    }
    const ValueId fv = g.external("odin_f", Shape{w.classes}, f_.data());
    g.add_node("odin.g_and_f", "head", {u, hv}, {fv}, w.has_g() ? double(w.mlp2) : 0.0, [this, gp, u, hv, fv] {
        const OodHeadWeights& W = w_;
        const float* hh = gp->data(hv);
        float* ff = gp->data(fv);
        if (!W.has_g()) {   // cls: the logits are the score
            g_ = 1;
            g_logit_ = 0;
            std::copy(hh, hh + W.classes, ff);
            return;
        }
        const float* uu = gp->data(u);
        double acc = 0;  // a 256-long dot product: double keeps it independent of summation order
        for (int i = 0; i < W.mlp2; ++i) acc += double(W.g_weight[i]) * uu[i];
        const float lin = static_cast<float>(acc) + W.g_bias;
        g_logit_ = lin * W.g_bn_scale + W.g_bn_shift;
        g_ = 1.0f / (1.0f + std::exp(-g_logit_));
        for (int i = 0; i < W.classes; ++i) ff[i] = hh[i] / g_;
    });
    for (ValueId v : {a1_, a2_, pooled_, z1_, z2_, u_})
        if (v >= 0) g.keep(v);
    g.plan();
}

void OodHead::forward(const float* x) {
    if (x != input_.data()) std::copy(x, x + input_.size(), input_.begin());
    graph_.run();
}

}  // namespace exot
