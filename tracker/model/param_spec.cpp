#include "tracker/model/param_spec.h"

#include <map>

#include "weights_format/weights_file.h"

namespace exot {
namespace {

using Rows = std::vector<ParamSpec>;

void add(Rows& r, const std::string& name, std::vector<int64_t> shape) { r.push_back({name, std::move(shape), false}); }

// tracked: nn.BatchNorm (has num_batches_tracked); the backbone's FrozenBatchNorm2d has not.
void add_bn(Rows& r, const std::string& p, int64_t c, bool tracked) {
    add(r, p + ".weight", {c});
    add(r, p + ".bias", {c});
    add(r, p + ".running_mean", {c});
    add(r, p + ".running_var", {c});
    if (tracked) r.push_back({p + ".num_batches_tracked", {}, true});
}

void add_linear(Rows& r, const std::string& p, int64_t out, int64_t in) {
    add(r, p + ".weight", {out, in});
    add(r, p + ".bias", {out});
}

void add_attn(Rows& r, const std::string& p, int64_t d) {
    add(r, p + ".in_proj_weight", {3 * d, d});
    add(r, p + ".in_proj_bias", {3 * d});
    add_linear(r, p + ".out_proj", d, d);
}

void add_ln(Rows& r, const std::string& p, int64_t d) {
    add(r, p + ".weight", {d});
    add(r, p + ".bias", {d});
}

bool ends_with(const std::string& s, const std::string& t) {
    return s.size() >= t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
}

}  // namespace

std::vector<ParamSpec> expected_params(const ExotConfig& c) {
    Rows r;
    const std::string b = "backbone.0.body.";
    const int64_t w = c.backbone_width;
    add(r, b + "conv1.weight", {w, 3, 7, 7});
    add_bn(r, b + "bn1", w, false);
    int64_t inplanes = w;
    for (size_t li = 0; li < c.backbone_layers.size(); ++li) {
        const int64_t planes = w << li;
        for (int bi = 0; bi < c.backbone_layers[li]; ++bi) {
            const std::string p = b + "layer" + std::to_string(li + 1) + "." + std::to_string(bi) + ".";
            add(r, p + "conv1.weight", {planes, inplanes, 1, 1});
            add_bn(r, p + "bn1", planes, false);
            add(r, p + "conv2.weight", {planes, planes, 3, 3});
            add_bn(r, p + "bn2", planes, false);
            add(r, p + "conv3.weight", {planes * 4, planes, 1, 1});
            add_bn(r, p + "bn3", planes * 4, false);
            if (bi == 0) {
                add(r, p + "downsample.0.weight", {planes * 4, inplanes, 1, 1});
                add_bn(r, p + "downsample.1", planes * 4, false);
            }
            inplanes = planes * 4;
        }
    }
    const int64_t d = c.hidden_dim, ff = c.ffn_dim;
    for (int i = 0; i < c.enc_layers; ++i) {
        const std::string p = "transformer.encoder.layers." + std::to_string(i) + ".";
        add_attn(r, p + "self_attn", d);
        add_linear(r, p + "linear1", ff, d);
        add_linear(r, p + "linear2", d, ff);
        add_ln(r, p + "norm1", d);
        add_ln(r, p + "norm2", d);
    }
    for (int i = 0; i < c.dec_layers; ++i) {
        const std::string p = "transformer.decoder.layers." + std::to_string(i) + ".";
        add_attn(r, p + "self_attn", d);
        add_attn(r, p + "multihead_attn", d);
        add_linear(r, p + "linear1", ff, d);
        add_linear(r, p + "linear2", d, ff);
        add_ln(r, p + "norm1", d);
        add_ln(r, p + "norm2", d);
        add_ln(r, p + "norm3", d);
    }
    add_ln(r, "transformer.decoder.norm", d);
    const int64_t chans[5] = {d, c.corner_channels[0], c.corner_channels[1], c.corner_channels[2], c.corner_channels[3]};
    for (const char* br : {"tl", "br"}) {
        for (int i = 0; i < 4; ++i) {
            const std::string p = "box_head.conv" + std::to_string(i + 1) + "_" + br + ".";
            add(r, p + "0.weight", {chans[i + 1], chans[i], 3, 3});
            add(r, p + "0.bias", {chans[i + 1]});
            add_bn(r, p + "1", chans[i + 1], true);
        }
        add(r, std::string("box_head.conv5_") + br + ".weight", {1, chans[4], 1, 1});
        add(r, std::string("box_head.conv5_") + br + ".bias", {1});
    }
    add(r, "query_embed.weight", {c.num_queries, d});
    add(r, "bottleneck.weight", {d, c.backbone_channels(), 1, 1});
    add(r, "bottleneck.bias", {d});
    int64_t prev = d;
    for (int i = 0; i < c.cls_head_layers; ++i) {
        const int64_t out = i + 1 == c.cls_head_layers ? 1 : d;
        add_linear(r, "cls_head.layers." + std::to_string(i), out, prev);
        prev = out;
    }
    if (c.ood_head) {
        const int64_t rd = c.ood_reduce_dim, m1 = c.ood_mlp_dims[0], m2 = c.ood_mlp_dims[1];
        // The cls head is upstream's CLS_MLP under obj_cls.; every other head is odin_cls.
        const std::string p = ood_param_prefix(c);
        if (c.ood_has_reduce()) {
            add(r, p + "reduceNet.1.weight", {rd, d, 3, 3});
            add_bn(r, p + "reduceNet.2", rd, true);
            add(r, p + "reduceNet.4.weight", {rd, rd, 3, 3});
            add_bn(r, p + "reduceNet.5", rd, true);
        }
        add_linear(r, p + "layers.0", m1, c.ood_has_reduce() ? rd : d);
        add_linear(r, p + "layers.1", m2, m1);
        if (c.ood_type == OodHeadType::Cls) {
            add_linear(r, p + "layers.2", c.ood_classes, m2);
        } else {
            add_linear(r, p + "h", c.ood_classes, m2);   // cos / euc keep h.bias unused
            add_linear(r, p + "g.0", 1, m2);
            add_bn(r, p + "g.1", 1, true);
        }
    }
    return r;
}

std::string ood_param_prefix(const ExotConfig& c) { return c.ood_type == OodHeadType::Cls ? "obj_cls." : "odin_cls."; }

void check_params(const WeightsFile& f, const ExotConfig& c) {
    if (c.ood_head && c.ood_input == OodHeadInput::Hs && f.find("odin_cls.reduceNet.1.weight"))
        f.fail("the OOD head reads hs (the " + std::to_string(c.hidden_dim) +
               "-value decoder output) but the file holds odin_cls.reduceNet.*: "
               "upstream's ODIN_MLP for hs, whose reduce convolutions need a 20x20 map and whose first linear "
               "layer takes the reduce width, so it cannot run on hs (upstream fails on frame 1). Convert a checkpoint "
               "without odin_cls.reduceNet (the ODIN_large_MLP layout) instead");
    std::vector<std::string> problems;
    std::map<std::string, bool> expected;
    for (const ParamSpec& p : expected_params(c)) {
        expected[p.name] = true;
        const TensorInfo* t = f.find(p.name);
        if (!t) {
            problems.push_back("tensor '" + p.name + "' is missing");
            continue;
        }
        if (t->shape != p.shape) {
            std::string got, want;
            for (int64_t v : t->shape) got += (got.empty() ? "" : ",") + std::to_string(v);
            for (int64_t v : p.shape) want += (want.empty() ? "" : ",") + std::to_string(v);
            problems.push_back("tensor '" + p.name + "' has shape [" + got + "], the config implies [" + want + "]");
        } else if ((t->dtype == DType::I64) != p.is_int) {
            problems.push_back("tensor '" + p.name + "' has dtype " + dtype_name(t->dtype));
        }
    }
    for (const TensorInfo& t : f.tensors())
        if (!expected.count(t.name)) problems.push_back("unexpected tensor '" + t.name + "'");
    if (problems.empty()) return;
    std::string msg = problems[0];
    for (size_t i = 1; i < problems.size() && i < 3; ++i) msg += "; " + problems[i];
    if (problems.size() > 3) msg += "; and " + std::to_string(problems.size() - 3) + " more";
    f.fail("weights do not match the config: " + msg);
}

ParamCount count_params(const WeightsFile& f) {
    ParamCount pc;
    for (const TensorInfo& t : f.tensors()) {
        pc.state_values += t.numel();
        pc.bytes += static_cast<int64_t>(t.nbytes);
        if (t.dtype == DType::I64) continue;
        if (ends_with(t.name, ".running_mean") || ends_with(t.name, ".running_var")) continue;
        // The backbone's batch norms are FrozenBatchNorm2d: weight and bias are buffers.
        const bool backbone_bn = t.name.rfind("backbone.", 0) == 0 &&
                                 (t.name.find(".bn") != std::string::npos || t.name.find(".downsample.1.") != std::string::npos);
        if (backbone_bn) continue;
        pc.parameters += t.numel();
    }
    return pc;
}

}  // namespace exot
