// The ResNet backbone (bottleneck blocks, torchvision v1.5: stride in the 3x3 conv) from the
// stem to layer3 (stride 16), each frozen batch norm applied after its convolution and every
// sum in PyTorch's (oneDNN's) order, so the features equal PyTorch's bit for bit (see
// make_conv2d_onednn_order), and the 1x1 "bottleneck" projection to the transformer width.
// Weights are prepared once and shared by the template and search graphs.
#pragma once

#include <string>
#include <vector>

#include "tracker/model/graph_ops.h"
#include "tracker/model/layer_store.h"
#include "tracker/model/model_config.h"

namespace exot {

class WeightsFile;

struct BottleneckBlock {
    const Conv2dLayer* conv1 = nullptr;
    const Conv2dLayer* conv2 = nullptr;
    const Conv2dLayer* conv3 = nullptr;
    const Conv2dLayer* downsample = nullptr;  // first block of a layer only
};

struct Backbone {
    const Conv2dLayer* stem = nullptr;         // 7x7/2 conv + BN + ReLU
    std::vector<std::vector<BottleneckBlock>> layers;
    const Conv2dLayer* projection = nullptr;   // 1x1 conv to hidden_dim, with bias
};

Backbone load_backbone(const WeightsFile& f, const ExotConfig& cfg, LayerStore& store);

struct BackboneNodes {
    FeatureMap layer3;     // [H/16, W/16, backbone_channels]
    FeatureMap projected;  // [H/16, W/16, hidden_dim] = the tokens fed to the transformer
};

// Adds the backbone's nodes for an input image [size, size, 3]; names are prefixed by `tag`.
// The projection writes into `projected_out` when given (an external value), else a new value.
BackboneNodes add_backbone(Graph& g, const Backbone& b, const FeatureMap& input, const std::string& tag,
                           ValueId projected_out = -1, const GemmKernelSet& k = our_gemm_kernels());

}  // namespace exot
