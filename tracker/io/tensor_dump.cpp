#include "tracker/io/tensor_dump.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "tracker/io/atomic_file.h"
#include "tracker/model/exot_network.h"
#include "tracker/model/ood_gradient.h"

namespace exot {
namespace {

// [H, W, C] -> [1, C, H, W]
DumpTensor nchw(const std::string& name, const float* hwc, int64_t H, int64_t W, int64_t C) {
    DumpTensor t{name, {1, C, H, W}, std::vector<float>(size_t(H * W * C))};
    for (int64_t y = 0; y < H; ++y)
        for (int64_t x = 0; x < W; ++x)
            for (int64_t c = 0; c < C; ++c) t.data[size_t((c * H + y) * W + x)] = hwc[(y * W + x) * C + c];
    return t;
}

DumpTensor tokens(const std::string& name, const float* p, int64_t n, int64_t d) {
    return {name, {n, 1, d}, std::vector<float>(p, p + n * d)};
}

DumpTensor flat(const std::string& name, std::vector<int64_t> shape, const float* p, int64_t n) {
    return {name, std::move(shape), std::vector<float>(p, p + n)};
}

DumpTensor mask(const std::string& name, const uint8_t* m, int64_t n) {
    DumpTensor t{name, {1, n}, std::vector<float>(size_t(n))};
    for (int64_t i = 0; i < n; ++i) t.data[size_t(i)] = m[i] ? 1.f : 0.f;
    return t;
}

const Tensor need(ExotNetwork& net, const std::string& name) {
    Tensor t = net.find(name);
    if (t.empty()) throw std::logic_error("dump: tensor '" + name + "' is not kept by the network");
    return t;
}

}  // namespace

std::vector<DumpTensor> collect_dump(ExotNetwork& net, const OdinStepView* odin) {
    const ExotConfig& c = net.config();
    const int64_t d = c.hidden_dim, T = c.template_size, S = c.search_size, tf = c.template_feat(),
                  sf = c.search_feat(), tt = net.template_tokens(), st = net.search_tokens(),
                  L = net.sequence_length(), C3 = c.backbone_channels();
    std::vector<DumpTensor> out;
    out.push_back(nchw("template_input", net.template_input(), T, T, 3));
    out.push_back(nchw("template_layer3", need(net, "template.layer3." + std::to_string(c.backbone_layers[2] - 1) + ".conv3").data(), tf, tf, C3));
    out.push_back(tokens("template_feat", net.sequence_feat(), tt, d));
    out.push_back(tokens("template_pos", net.sequence_pos(), tt, d));
    out.push_back(mask("template_mask", net.sequence_mask(), tt));
    out.push_back(nchw("search_input", net.search_input(), S, S, 3));
    out.push_back(nchw("search_layer3", need(net, "search.layer3." + std::to_string(c.backbone_layers[2] - 1) + ".conv3").data(), sf, sf, C3));
    out.push_back(tokens("search_feat", net.search_feat(), st, d));
    out.push_back(tokens("search_pos", net.sequence_pos() + 2 * tt * d, st, d));
    out.push_back(mask("search_mask", net.sequence_mask() + 2 * tt, st));
    out.push_back(tokens("seq_feat", net.sequence_feat(), L, d));
    out.push_back(tokens("seq_pos", net.sequence_pos(), L, d));
    out.push_back(mask("seq_mask", net.sequence_mask(), L));
    out.push_back(tokens("enc_memory", need(net, "encoder." + std::to_string(c.enc_layers - 1) + ".norm2").data(), L, d));
    out.push_back(flat("dec_hs", {1, 1, 1, d}, need(net, "decoder.norm").data(), d));
    out.push_back(nchw("corner_opt_feat", need(net, "corner_opt_feat").data(), sf, sf, d));
    for (const char* b : {"tl", "br"}) {
        out.push_back(flat(std::string("corner_score_") + b, {1, 1, sf, sf}, need(net, std::string("corner_score_") + b).data(), sf * sf));
        out.push_back(flat(std::string("corner_prob_") + b, {1, sf * sf}, need(net, std::string("corner_prob_") + b).data(), sf * sf));
    }
    const float* tl = need(net, "corner.tl.xy").data();
    const float* br = need(net, "corner.br.xy").data();
    const float coords[4] = {tl[0], tl[1], br[0], br[1]};
    out.push_back(flat("corner_coords_px", {1, 4}, coords, 4));
    out.push_back(flat("pred_boxes", {1, 1, 4}, net.pred_box(), 4));
    const float logit = net.conf_logit();
    out.push_back(flat("cls_logit", {1, 1, 1}, &logit, 1));
    if (OodHead* ood = net.ood_head()) {
        const OodHeadWeights& w = ood->weights();
        const bool cls = !w.has_g();
        // The head input and its gradient in upstream's layout: (1, C, tokens) or, for hs, (1, C).
        auto head_layout = [&](const std::string& name, const float* p) {
            if (!w.has_reduce) return flat(name, {1, d}, p, d);
            DumpTensor t = nchw(name, p, sf, sf, d);
            t.shape = {1, d, sf * sf};
            return t;
        };
        out.push_back(head_layout("odin_batch_feat", ood->input()));
        if (c.ood_input == OodHeadInput::SimFeat) {
            out.push_back(flat("sim_att", {1, st, 1}, need(net, "corner_similarity").data(), st));
            out.push_back(flat("sim_l1norm", {1, 1, d}, net.sim_l1norm(), d));
        }
        if (w.has_reduce) {
            const int64_t r = w.in_size / 2 + w.in_size % 2;
            out.push_back(nchw("odin_reduce", ood->reduce_out(), r, r, w.reduce));
            out.push_back(flat("odin_pooled", {1, w.reduce}, ood->pooled(), w.reduce));
        }
        out.push_back(flat("odin_fc0", {1, w.mlp1}, ood->fc1_out(), w.mlp1));
        out.push_back(flat("odin_fc1", {1, w.mlp2}, ood->fc2_out(), w.mlp2));
        out.push_back(flat("odin_feat", {1, w.mlp2}, ood->feat(), w.mlp2));
        if (w.type == OodHeadType::Cos) {
            out.push_back(flat("odin_feat_norm", {1, w.mlp2}, ood->feat_norm(), w.mlp2));
            out.push_back(flat("odin_w_norm", {w.classes, w.mlp2}, w.h_weight_norm.data(), int64_t(w.classes) * w.mlp2));
        }
        if (cls) {
            out.push_back(flat("cls_logits", {1, w.classes}, ood->f(), w.classes));
        } else {
            out.push_back(flat("odin_h", {1, w.classes}, ood->h(), w.classes));
            const float g = ood->g(), gl = ood->g_logit();
            out.push_back(flat("odin_g", {1, 1}, &g, 1));
            out.push_back(flat("odin_g_logit", {1, 1}, &gl, 1));
            out.push_back(flat("odin_f", {1, w.classes}, ood->f(), w.classes));
        }
        if (odin && odin->grad) {
            out.push_back(head_layout("odin_grad_batch_feat", odin->grad));
            out.push_back(head_layout("odin_grad_sign_std", odin->sign));
            out.push_back(head_layout("odin_batch_feat_perturbed", odin->x_hat));
            const OodHead& q = *odin->perturbed;
            if (cls) {
                out.push_back(flat("cls_logits_perturbed", {1, w.classes}, q.f(), w.classes));
            } else {
                const float gq = q.g();
                out.push_back(flat("odin_h_perturbed", {1, w.classes}, q.h(), w.classes));
                out.push_back(flat("odin_g_perturbed", {1, 1}, &gq, 1));
                out.push_back(flat("odin_f_perturbed", {1, w.classes}, q.f(), w.classes));
            }
        }
    }
    return out;
}

void write_dump(const std::string& dir, const std::vector<DumpTensor>& tensors) {
    for (const std::string& p : {dir, dir + "/tensors"})
        if (::mkdir(p.c_str(), 0755) != 0 && errno != EEXIST)
            throw std::runtime_error(p + ": cannot create folder: " + std::strerror(errno));
    // Every file complete or absent; the index last, so an index lists only finished tensors.
    std::string index = "name\tshape\tfile\n";
    for (const DumpTensor& t : tensors) {
        std::string shape;
        for (int64_t s : t.shape) shape += (shape.empty() ? "" : ",") + std::to_string(s);
        const std::string file = "tensors/" + t.name + ".bin";
        index += t.name + "\t" + shape + "\t" + file + "\n";
        AtomicFile b(dir + "/" + file);
        b.write(t.data.data(), t.data.size() * sizeof(float));
        b.commit();
    }
    write_file_atomically(dir + "/tensors.tsv", index);
}

}  // namespace exot
