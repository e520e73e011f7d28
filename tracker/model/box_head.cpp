#include "tracker/model/box_head.h"

#include "kernels/ops/elementwise.h"
#include "kernels/ops/soft_argmax.h"
#include "weights_format/weights_file.h"

namespace exot {

CornerHead load_corner_head(const WeightsFile& f, const ExotConfig& cfg, LayerStore& st) {
    CornerHead h;
    const int chans[5] = {cfg.hidden_dim, cfg.corner_channels[0], cfg.corner_channels[1], cfg.corner_channels[2],
                          cfg.corner_channels[3]};
    for (const char* br : {"tl", "br"}) {
        auto& tower = std::string(br) == "tl" ? h.tl : h.br;
        for (int i = 0; i < 4; ++i) {
            const std::string p = "box_head.conv" + std::to_string(i + 1) + "_" + br;
            const Conv2dShape s{chans[i], chans[i + 1], 3, 3, 1, 1};
            const FoldedBatchNorm bn = fold_batch_norm(f, p + ".1");
            tower[static_cast<size_t>(i)] =
                st.add(make_conv2d(s, tensor_f32(f, p + ".0.weight", int64_t(chans[i + 1]) * chans[i] * 9),
                                   tensor_f32(f, p + ".0.bias", chans[i + 1]), bn.scale.data(), bn.shift.data()));
        }
        const std::string p = std::string("box_head.conv5_") + br;
        const Conv2dShape s{chans[4], 1, 1, 1, 1, 0};
        const Conv2dLayer* score = st.add(make_conv2d(s, tensor_f32(f, p + ".weight", chans[4]),
                                                      tensor_f32(f, p + ".bias", 1), nullptr, nullptr));
        (std::string(br) == "tl" ? h.tl_score : h.br_score) = score;
    }
    return h;
}

ConfidenceHead load_confidence_head(const WeightsFile& f, const ExotConfig& cfg, LayerStore& st) {
    ConfidenceHead h;
    const int64_t d = cfg.hidden_dim;
    for (int i = 0; i < cfg.cls_head_layers; ++i) {
        const int64_t out = i + 1 == cfg.cls_head_layers ? 1 : d;
        const std::string p = "cls_head.layers." + std::to_string(i);
        h.layers.push_back(st.add(pack_weights(tensor_f32(f, p + ".weight", out * d), out, d, d)));
        h.biases.push_back(tensor_f32(f, p + ".bias", out));
    }
    return h;
}

void add_corner_head(Graph& g, const CornerHead& h, const ExotConfig& cfg, ValueId memory, int64_t L, ValueId hs,
                     ValueId pred_box, const GemmKernelSet& k) {
    const int fs = cfg.search_feat();
    const int64_t d = cfg.hidden_dim, n = int64_t(fs) * fs, first = L - n;
    Graph* gp = &g;
    // opt_feat = enc * (enc . hs): each search token scaled by its similarity to the decoder output
    const ValueId sim = g.value("corner_similarity", Shape{n});
    const auto gemm = k.gemm;
    g.add_node("corner.similarity", "gemm", {memory, hs}, {sim}, double(n) * d, [=] {
        gemm(n, 1, d, gp->data(memory) + first * d, d, gp->data(hs), 1, false, gp->data(sim), 1, 1.f, 0.f);
    });
    const ValueId opt = g.value("corner_opt_feat", Shape{fs, fs, d});
    g.add_node("corner.weight_tokens", "scale", {memory, sim}, {opt}, double(n) * d,
               [=] { scale_rows(n, d, gp->data(memory) + first * d, gp->data(sim), gp->data(opt)); });
    const FeatureMap opt_map{opt, fs, fs, static_cast<int>(d)};
    ValueId coords[2];
    const char* names[2] = {"tl", "br"};
    for (int b = 0; b < 2; ++b) {
        const auto& tower = b == 0 ? h.tl : h.br;
        FeatureMap x = opt_map;
        for (int i = 0; i < 4; ++i)
            x = add_conv(g, k, std::string("corner.") + names[b] + ".conv" + std::to_string(i + 1), *tower[static_cast<size_t>(i)], x, true);
        const FeatureMap score = add_conv(g, k, std::string("corner_score_") + names[b], b == 0 ? *h.tl_score : *h.br_score, x, false);
        const ValueId prob = g.value(std::string("corner_prob_") + names[b], Shape{n});
        coords[b] = g.value(std::string("corner.") + names[b] + ".xy", Shape{2});
        const ValueId xy = coords[b];
        const float cell = static_cast<float>(cfg.search_size) / static_cast<float>(fs);
        g.add_node(std::string("corner.") + names[b] + ".soft_argmax", "softmax", {score.id}, {prob, xy}, 0, [=] {
            float* c = gp->data(xy);
            soft_argmax(gp->data(score.id), fs, fs, cell, &c[0], &c[1], gp->data(prob));
        });
    }
    const float size = static_cast<float>(cfg.search_size);
    const ValueId tl = coords[0], br = coords[1];
    g.add_node("corner.box", "box", {tl, br}, {pred_box}, 0, [=] {
        // (x_tl, y_tl, x_br, y_br) / size, then xyxy -> cxcywh, float32 as upstream
        const float x0 = gp->data(tl)[0] / size, y0 = gp->data(tl)[1] / size;
        const float x1 = gp->data(br)[0] / size, y1 = gp->data(br)[1] / size;
        float* o = gp->data(pred_box);
        o[0] = (x0 + x1) / 2.0f;
        o[1] = (y0 + y1) / 2.0f;
        o[2] = x1 - x0;
        o[3] = y1 - y0;
    });
}

void add_confidence_head(Graph& g, const ConfidenceHead& h, ValueId hs, ValueId logit, const GemmKernelSet& k) {
    ValueId x = hs;
    const size_t n = h.layers.size();
    for (size_t i = 0; i + 1 < n; ++i)
        x = add_linear(g, k, "cls_head." + std::to_string(i), *h.layers[i], h.biases[i], x, 1, -1, 0, true);
    const PackedMatrix* last = h.layers[n - 1];
    const float* bias = h.biases[n - 1];
    Graph* gp = &g;
    const ValueId in = x;
    const auto gemm_packed = k.gemm_packed;
    g.add_node("cls_head." + std::to_string(n - 1), "gemm", {in}, {logit}, double(last->k()), [=] {
        GemmEpilogue ep;
        ep.bias = bias;
        gemm_packed(1, gp->data(in), last->k(), *last, gp->data(logit), 1, ep);
    });
}

}  // namespace exot
