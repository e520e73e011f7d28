#include "tracker/model/exot_network.h"

#include <chrono>
#include <cstring>

#include "tracker/model/ood_head_input.h"
#include "tracker/model/param_spec.h"
#include "weights_format/weights_file.h"

namespace exot {

std::shared_ptr<const ExotWeights> ExotWeights::load(const std::string& path, Precision precision) {
    require_precision(precision);
    return load(std::make_shared<const WeightsFile>(path), precision);
}

std::shared_ptr<const ExotWeights> ExotWeights::load(std::shared_ptr<const WeightsFile> file, Precision precision) {
    require_precision(precision);
    auto w = std::make_shared<ExotWeights>();
    w->file = file;
    w->cfg = parse_exot_config(file->config());
    check_params(*file, w->cfg);
    w->backbone = load_backbone(*file, w->cfg, w->store);
    w->transformer = load_transformer(*file, w->cfg, w->store);
    w->corner = load_corner_head(*file, w->cfg, w->store);
    w->confidence = load_confidence_head(*file, w->cfg, w->store);
    // int8: everything loaded so far, and the attention products. The OOD head is added after:
    // only its two convolutions become int8. Its linear layers stay fp32 (the whole head in int8
    // put the fixture's perturbed score 2.35% from fp32, over the 2% bound; the convolutions
    // alone 1.52%), and so does its input gradient (its own fp32 weights).
    if (precision == Precision::INT8) {
        convert_to_int8(w->store);
        w->transformer.int8_attention = true;
    }
    if (w->cfg.ood_head) {
        w->ood = load_ood_head(*file, w->cfg, w->store);
        if (precision == Precision::INT8) convert_ood_head_convs_to_int8(w->ood);
    }
    w->precision = precision;
    if (const int m = precision_winograd_tile(precision)) use_winograd(w->store, m);
    if (precision_is_bf16(precision)) convert_to_bf16(w->store);
    return w;
}

ExotNetwork::ExotNetwork(std::shared_ptr<const ExotWeights> weights, bool keep, const GemmKernelSet& kernels)
    : w_(std::move(weights)), kernels_(&kernels) {
    const ExotConfig& c = w_->cfg;
    const int d = c.hidden_dim, T = c.template_size, S = c.search_size;
    tt_ = c.template_feat() * c.template_feat();
    st_ = c.search_feat() * c.search_feat();
    L_ = 2 * tt_ + st_;
    template_in_.assign(size_t(T) * T * 3, 0.f);
    search_in_.assign(size_t(S) * S * 3, 0.f);
    template_feat_.assign(size_t(tt_) * d, 0.f);
    seq_.assign(size_t(L_) * d, 0.f);
    pos_.assign(size_t(L_) * d, 0.f);
    mask_.assign(size_t(L_), 0);
    box_.assign(4, 0.f);
    logit_.assign(1, 0.f);

    {   // template graph
        Graph& g = template_graph_;
        const FeatureMap in{g.external("template_input", Shape{T, T, 3}, template_in_.data()), T, T, 3};
        const ValueId out = g.external("template_feat", Shape{tt_, d}, template_feat_.data());
        const BackboneNodes b = add_backbone(g, w_->backbone, in, "template", out, kernels);
        if (keep) g.keep(b.layer3.id);
        g.plan();
    }
    {   // search graph
        Graph& g = search_graph_;
        const FeatureMap in{g.external("search_input", Shape{S, S, 3}, search_in_.data()), S, S, 3};
        const ValueId search_tokens =
            g.external("search_feat", Shape{st_, d}, seq_.data() + size_t(2 * tt_) * d);
        const BackboneNodes b = add_backbone(g, w_->backbone, in, "search", search_tokens, kernels);
        if (keep) g.keep(b.layer3.id);
        const ValueId seq = g.external("seq_feat", Shape{L_, d}, seq_.data());
        const ValueId pos = g.external("seq_pos", Shape{L_, d}, pos_.data());
        // The encoder reads seq_feat, which the search projection above has just written.
        const ValueId memory = add_encoder(g, w_->transformer, seq, pos, mask_.data(), L_, kernels);
        const ValueId hs = add_decoder(g, w_->transformer, memory, pos, mask_.data(), L_, kernels);
        const ValueId box = g.external("pred_boxes", Shape{4}, box_.data());
        add_corner_head(g, w_->corner, c, memory, L_, hs, box, kernels);
        const ValueId logit = g.external("cls_logit", Shape{1}, logit_.data());
        add_confidence_head(g, w_->confidence, hs, logit, kernels);
        memory_ = memory;
        hs_ = hs;
        opt_feat_ = g.find("corner_opt_feat");
        if (c.ood_head) switch (c.ood_input) {
            case OodHeadInput::EncFeat: g.keep(memory); break;
            case OodHeadInput::SimFeat: g.keep(opt_feat_); g.keep(g.find("corner_similarity")); break;
            case OodHeadInput::Hs: g.keep(hs); break;
            case OodHeadInput::Backbone: break;
        }
        if (keep) {
            for (const char* n : {"corner_opt_feat", "corner_score_tl", "corner_score_br", "corner_prob_tl",
                                  "corner_prob_br", "corner.tl.xy", "corner.br.xy"})
                g.keep(g.find(n));
            g.keep(memory);
            g.keep(hs);
        }
        g.plan();
    }
    if (c.ood_head) {
        ood_ = std::make_unique<OodHead>(w_->ood, kernels);
        if (c.ood_input == OodHeadInput::SimFeat) {
            ood_in_.assign(size_t(st_) * d, 0.f);
            sim_l1norm_.assign(size_t(d), 0.f);
        }
    }
}

const float* ExotNetwork::ood_input() {
    const ExotConfig& c = w_->cfg;
    const int d = c.hidden_dim;
    switch (c.ood_input) {
        case OodHeadInput::EncFeat:   // the encoder's search tokens: the last st_ rows of memory
            return search_graph_.data(memory_) + size_t(2 * tt_) * d;
        case OodHeadInput::SimFeat:
            sim_feat_normalize(search_graph_.data(opt_feat_), st_, d, ood_in_.data(), sim_l1norm_.data());
            return ood_in_.data();
        case OodHeadInput::Hs:
            return search_graph_.data(hs_);
        case OodHeadInput::Backbone: break;
    }
    return search_feat();
}

void ExotNetwork::run_template(int slot) {
    template_graph_.run();
    const size_t n = template_feat_.size();
    std::memcpy(seq_.data() + size_t(slot) * n, template_feat_.data(), n * sizeof(float));
}

void ExotNetwork::run_search() {
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    search_graph_.run();
    const auto t1 = clock::now();
    if (ood_) ood_->forward(ood_input());
    search_ms_ = std::chrono::duration<double, std::milli>(clock::now() - t0).count();
    ood_ms_ = std::chrono::duration<double, std::milli>(clock::now() - t1).count();
}

Tensor ExotNetwork::find(const std::string& name) {
    for (Graph* g : {&template_graph_, &search_graph_, ood_ ? &ood_->graph() : nullptr}) {
        if (!g) continue;
        const ValueId id = g->find(name);
        if (id >= 0) return g->tensor(id);
    }
    return Tensor();
}

}  // namespace exot
