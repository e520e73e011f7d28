#include "tracker/model/backbone.h"

#include "kernels/ops/pooling.h"
#include "weights_format/weights_file.h"

namespace exot {
namespace {

const Conv2dLayer* conv_bn(const WeightsFile& f, LayerStore& st, const std::string& conv, const std::string& bn,
                           int cin, int cout, int k, int stride, int pad) {
    const Conv2dShape s{cin, cout, k, k, stride, pad};
    const float* w = tensor_f32(f, conv + ".weight", int64_t(cout) * cin * k * k);
    const FoldedBatchNorm b = fold_batch_norm(f, bn);
    // PyTorch's rounding, not the folded one: see make_conv2d_onednn_order.
    return st.add(make_conv2d_onednn_order(s, w, nullptr, b.scale.data(), b.shift.data()));
}

}  // namespace

Backbone load_backbone(const WeightsFile& f, const ExotConfig& cfg, LayerStore& st) {
    Backbone b;
    const std::string p = "backbone.0.body.";
    const int w = cfg.backbone_width;
    b.stem = conv_bn(f, st, p + "conv1", p + "bn1", 3, w, 7, 2, 3);
    int inplanes = w;
    for (size_t li = 0; li < cfg.backbone_layers.size(); ++li) {
        const int planes = w << li;
        const int stride = li == 0 ? 1 : 2;
        std::vector<BottleneckBlock> blocks;
        for (int bi = 0; bi < cfg.backbone_layers[li]; ++bi) {
            const std::string q = p + "layer" + std::to_string(li + 1) + "." + std::to_string(bi) + ".";
            BottleneckBlock blk;
            const int s = bi == 0 ? stride : 1;
            blk.conv1 = conv_bn(f, st, q + "conv1", q + "bn1", inplanes, planes, 1, 1, 0);
            blk.conv2 = conv_bn(f, st, q + "conv2", q + "bn2", planes, planes, 3, s, 1);
            blk.conv3 = conv_bn(f, st, q + "conv3", q + "bn3", planes, planes * 4, 1, 1, 0);
            if (bi == 0) {
                blk.downsample = conv_bn(f, st, q + "downsample.0", q + "downsample.1", inplanes, planes * 4, 1, s, 0);
                st.int8_keeps_fp32.insert(blk.downsample);
            }
            blocks.push_back(blk);
            inplanes = planes * 4;
        }
        b.layers.push_back(std::move(blocks));
    }
    const Conv2dShape ps{inplanes, cfg.hidden_dim, 1, 1, 1, 0};
    b.projection = st.add(make_conv2d_onednn_order(
        ps, tensor_f32(f, "bottleneck.weight", int64_t(cfg.hidden_dim) * inplanes),
        tensor_f32(f, "bottleneck.bias", cfg.hidden_dim), nullptr, nullptr));
    // int8 leaves in fp32 what carries the whole signal rather than a branch's increment: a
    // shortcut projection is the residual stream itself, which the following blocks only add
    // to, and the projection is the feature the transformer and the OOD head read. Measured on
    // the seed-1 ST50 fixture: the feature's int8 error 2.7% relative L2 with every convolution
    // in int8, 1.7% with these in fp32 (each other convolution kept in fp32 alone moves it by at
    // most 0.1 points); the shortcuts and the projection are 4.5% of the frame's MACs.
    st.int8_keeps_fp32.insert(b.projection);
    return b;
}

BackboneNodes add_backbone(Graph& g, const Backbone& b, const FeatureMap& input, const std::string& tag,
                           ValueId projected_out, const GemmKernelSet& k) {
    FeatureMap x = add_conv(g, k, tag + ".stem", *b.stem, input, true);
    // 3x3/2 max pool, padding 1
    FeatureMap pooled;
    pooled.h = max_pool2d_output_size(x.h, 3, 2, 1);
    pooled.w = max_pool2d_output_size(x.w, 3, 2, 1);
    pooled.c = x.c;
    pooled.id = g.value(tag + ".maxpool", Shape{pooled.h, pooled.w, pooled.c});
    {
        Graph* gp = &g;
        const FeatureMap src = x;
        const ValueId o = pooled.id;
        g.add_node(tag + ".maxpool", "pool", {src.id}, {o}, 0,
                   [=] { max_pool2d_nhwc(gp->data(src.id), src.h, src.w, src.c, 3, 2, 1, gp->data(o)); });
    }
    x = pooled;
    for (size_t li = 0; li < b.layers.size(); ++li) {
        FeatureMap next_conv1_out;   // set when the previous block's conv3 node also ran this conv1
        for (size_t bi = 0; bi < b.layers[li].size(); ++bi) {
            const BottleneckBlock& blk = b.layers[li][bi];
            const std::string n = tag + ".layer" + std::to_string(li + 1) + "." + std::to_string(bi);
            const FeatureMap identity = blk.downsample ? add_conv(g, k, n + ".downsample", *blk.downsample, x, false) : x;
            FeatureMap y = next_conv1_out.id >= 0 ? next_conv1_out : add_conv(g, k, n + ".conv1", *blk.conv1, x, true);
            next_conv1_out = FeatureMap{};
            y = add_conv(g, k, n + ".conv2", *blk.conv2, y, true);
            // relu(bn3(conv3) + identity); with int8 weights fused with the next block's conv1.
            const BottleneckBlock* next = bi + 1 < b.layers[li].size() ? &b.layers[li][bi + 1] : nullptr;
            if (next && !next->downsample && pointwise_pair_fusable(k, *blk.conv3, *next->conv1, y)) {
                const std::string nn = tag + ".layer" + std::to_string(li + 1) + "." + std::to_string(bi + 1);
                const FeatureMapPair pair = add_pointwise_pair(g, n + ".conv3", *blk.conv3, y, identity.id, nn + ".conv1", *next->conv1);
                x = pair.a;
                next_conv1_out = pair.b;
            } else {
                x = add_conv(g, k, n + ".conv3", *blk.conv3, y, true, identity.id);
            }
        }
    }
    BackboneNodes out;
    out.layer3 = x;
    if (projected_out >= 0) {
        const Conv2dLayer* c = b.projection;
        FeatureMap p{projected_out, x.h, x.w, c->s.cout};
        Graph* gp = &g;
        const FeatureMap src = x;
        const auto conv2d = k.conv2d;
        g.add_node(tag + ".bottleneck", "conv", {src.id}, {projected_out}, double(x.h) * x.w * c->s.cin * c->s.cout,
                   [=] { conv2d(*c, gp->data(src.id), src.h, src.w, gp->data(projected_out), nullptr, false, nullptr); });
        out.projected = p;
    } else {
        out.projected = add_conv(g, k, tag + ".bottleneck", *b.projection, x, false);
    }
    return out;
}

}  // namespace exot
