// EXOT-ST built as graphs from a weights file: the template graph (backbone + projection on
// the template crop, run at initialisation and on template updates) and the search graph
// (backbone + projection on the search crop, encoder over [template 0, template 1, search]
// tokens, decoder, corner and confidence heads), plus the OOD head on the search tokens.
// Buffers are planned once at construction; running allocates nothing.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "engine/graph.h"
#include "tracker/model/backbone.h"
#include "tracker/model/box_head.h"
#include "tracker/model/layer_store.h"
#include "tracker/model/model_config.h"
#include "tracker/model/ood_head.h"
#include "tracker/model/precision.h"
#include "tracker/model/transformer.h"

namespace exot {

class WeightsFile;

// The loaded, packed weights: built once, shared read-only by any number of networks.
struct ExotWeights {
    std::shared_ptr<const WeightsFile> file;  // small vectors point into the mapping
    ExotConfig cfg;
    LayerStore store;
    Backbone backbone;
    Transformer transformer;
    CornerHead corner;
    ConfidenceHead confidence;
    OodHeadWeights ood;
    Precision precision = Precision::FP32;

    // Verifies the file against its config, folds batch norms and packs every weight, in fp32
    // or (bf16) then converted; throws when the CPU cannot run the precision (require_precision).
    static std::shared_ptr<const ExotWeights> load(const std::string& path, Precision precision = Precision::FP32);
    static std::shared_ptr<const ExotWeights> load(std::shared_ptr<const WeightsFile> file,
                                                   Precision precision = Precision::FP32);
};

class ExotNetwork {
public:
    // keep_intermediates: keep every named tensor alive for dumps (parity tests, --dump).
    // kernels: the GEMM-based kernels every node calls (ours, or the benchmark's baseline).
    explicit ExotNetwork(std::shared_ptr<const ExotWeights> weights, bool keep_intermediates = false,
                         const GemmKernelSet& kernels = our_gemm_kernels());

    const ExotConfig& config() const { return w_->cfg; }
    int template_tokens() const { return tt_; }
    int search_tokens() const { return st_; }
    int sequence_length() const { return L_; }

    // Inputs, written by the tracker before a run.
    float* template_input() { return template_in_.data(); }   // [T, T, 3] normalised
    float* search_input() { return search_in_.data(); }       // [S, S, 3] normalised
    float* sequence_pos() { return pos_.data(); }             // [L, d]: template 0, template 1, search
    uint8_t* sequence_mask() { return mask_.data(); }         // [L], 1 = padding

    // Template crop -> tokens of template slot 0 or 1 in the sequence.
    void run_template(int slot);
    // Search crop -> box, confidence, and (with an OOD head) h, g, f of the head input the config
    // names (ood_head_input.h).
    void run_search();

    // Wall time of the last run_search(): the search graph, and the OOD head's forward in it.
    double last_search_ms() const { return search_ms_; }
    double last_ood_ms() const { return ood_ms_; }

    const float* pred_box() const { return box_.data(); }  // normalised (cx, cy, w, h) in the crop
    float conf_logit() const { return logit_[0]; }
    const float* sequence_feat() const { return seq_.data(); }                 // [L, d]
    const float* search_feat() const { return seq_.data() + size_t(2 * tt_) * config().hidden_dim; }
    // sim_feat only: per-channel L1 sums of the last run_search() ([hidden]), else null.
    const float* sim_l1norm() const { return sim_l1norm_.empty() ? nullptr : sim_l1norm_.data(); }
    OodHead* ood_head() { return ood_.get(); }
    const OodHead* ood_head() const { return ood_.get(); }
    const GemmKernelSet& gemm_kernels() const { return *kernels_; }

    Graph& template_graph() { return template_graph_; }
    Graph& search_graph() { return search_graph_; }
    // A kept tensor by graph-value name (searched in the template graph, then the search graph);
    // empty when absent.
    Tensor find(const std::string& name);

private:
    std::shared_ptr<const ExotWeights> w_;
    const GemmKernelSet* kernels_;
    int tt_ = 0, st_ = 0, L_ = 0;
    std::vector<float> template_in_, search_in_, template_feat_, seq_, pos_, box_, logit_;
    std::vector<uint8_t> mask_;
    Graph template_graph_{"template"}, search_graph_{"search"};
    std::unique_ptr<OodHead> ood_;
    ValueId memory_ = -1, hs_ = -1, opt_feat_ = -1;   // what the OOD head input is taken from
    std::vector<float> ood_in_, sim_l1norm_;          // sim_feat's normalised input and its sums
    double search_ms_ = 0, ood_ms_ = 0;

    // The OOD head's input of the last search run (a pointer into the graph or ood_in_).
    const float* ood_input();
};

}  // namespace exot
