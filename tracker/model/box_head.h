// STARK's output heads on the transformer's results: the corner head (two conv towers over the
// search tokens weighted by their similarity to the decoder output, soft-argmax of each score
// map -> top-left and bottom-right corners) and the confidence MLP on the decoder output.
#pragma once

#include <array>
#include <vector>

#include "tracker/model/graph_ops.h"
#include "tracker/model/layer_store.h"
#include "tracker/model/model_config.h"

namespace exot {

class WeightsFile;

struct CornerHead {
    std::array<const Conv2dLayer*, 4> tl{}, br{};   // 3x3 conv + bias + BN + ReLU
    const Conv2dLayer* tl_score = nullptr;          // 1x1 conv to one channel
    const Conv2dLayer* br_score = nullptr;
};

struct ConfidenceHead {
    std::vector<const PackedMatrix*> layers;
    std::vector<const float*> biases;
};

CornerHead load_corner_head(const WeightsFile& f, const ExotConfig& cfg, LayerStore& store);
ConfidenceHead load_confidence_head(const WeightsFile& f, const ExotConfig& cfg, LayerStore& store);

// memory [L, d] (search tokens are the last feat*feat rows), hs [1, d].
// Writes the normalised (cx, cy, w, h) box into `pred_box` (an external value of 4 floats).
void add_corner_head(Graph& g, const CornerHead& h, const ExotConfig& cfg, ValueId memory, int64_t L, ValueId hs,
                     ValueId pred_box, const GemmKernelSet& k = our_gemm_kernels());
// Writes the confidence logit into `logit` (external, 1 float).
void add_confidence_head(Graph& g, const ConfidenceHead& h, ValueId hs, ValueId logit,
                         const GemmKernelSet& k = our_gemm_kernels());

}  // namespace exot
