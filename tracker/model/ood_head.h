// The out-of-distribution head of EXOT on its input x: a search-region map [feat, feat, hidden]
// (channel-last; bottleneck, encoder or similarity features) or, for hs, one [hidden] vector:
//   reduce:  conv3x3/2 -> BN -> ReLU -> conv3x3 -> BN -> global average pool (not for hs)
//   mlp:     Linear -> ReLU -> Linear -> ReLU = u
//   ori: h = Linear(u) (one logit per object class)
//   cos: h_k = n(u) . n(W_h[k]),  n(v) = v / (||v|| + 1e-4)       (h's bias unused, as upstream)
//   euc: h_k = -mean_j (u_j - W_h[k][j])^2                         (h's bias unused, as upstream)
//   g = sigmoid(BN1d(Linear(u))), f = h / g
//   cls: f = h = Linear(u), plain logits: no g.
// The forward keeps what the hand-derived input gradient (ood_gradient.*) needs.
#pragma once

#include <vector>

#include "engine/graph.h"
#include "tracker/model/graph_ops.h"
#include "tracker/model/layer_store.h"
#include "tracker/model/model_config.h"

namespace exot {

class WeightsFile;

struct OodHeadWeights {
    Conv2dLayer* conv1 = nullptr;   // stride 2, BN folded (in the LayerStore)
    Conv2dLayer* conv2 = nullptr;   // BN folded
    FoldedBatchNorm bn1, bn2;             // kept for the backward (scales of the folded convs)
    const float* conv1_oihw = nullptr;    // raw weights, for the transposed convolutions
    const float* conv2_oihw = nullptr;
    const PackedMatrix* fc1 = nullptr;
    const float* fc1_bias = nullptr;
    const PackedMatrix* fc2 = nullptr;
    const float* fc2_bias = nullptr;
    const PackedMatrix* h = nullptr;
    const float* h_bias = nullptr;
    const float* g_weight = nullptr;      // [mlp2]
    float g_bias = 0, g_bn_scale = 1, g_bn_shift = 0;
    const float* fc1_weight = nullptr;    // raw [out, in] weights for the backward
    const float* fc2_weight = nullptr;
    const float* h_weight = nullptr;
    std::vector<float> h_weight_norm;     // cos: the rows of h_weight over (their norm + 1e-4)
    int in_size = 0, in_channels = 0, reduce = 0, mlp1 = 0, mlp2 = 0, classes = 0;
    OodHeadType type = OodHeadType::Ori;
    bool has_reduce = true;               // false: hs, the input is one [in_channels] vector

    bool has_g() const { return type != OodHeadType::Cls; }
    int input_pixels() const { return has_reduce ? in_size * in_size : 1; }
    int64_t input_count() const { return int64_t(input_pixels()) * in_channels; }
};

// The head's parameters as the checkpoint holds them (conv OIHW, linear [out, in]), before any
// packing. The pointers must outlive the weights built from them.
struct OodHeadParams {
    int in_size = 0, in_channels = 0, reduce = 0, mlp1 = 0, mlp2 = 0, classes = 0;
    OodHeadType type = OodHeadType::Ori;
    bool has_reduce = true;              // false: no convolutions, fc1 reads the [in_channels] input
    const float* conv1_oihw = nullptr;   // [reduce, in_channels, 3, 3], stride 2
    const float* conv2_oihw = nullptr;   // [reduce, reduce, 3, 3]
    FoldedBatchNorm bn1, bn2;            // the batch norms after conv1 / conv2, [reduce] each
    const float* fc1_weight = nullptr;   // [mlp1, reduce] ([mlp1, in_channels] without reduce)
    const float* fc1_bias = nullptr;
    const float* fc2_weight = nullptr;   // [mlp2, mlp1]
    const float* fc2_bias = nullptr;
    const float* h_weight = nullptr;     // [classes, mlp2] (cls: its last linear layer)
    const float* h_bias = nullptr;
    const float* g_weight = nullptr;     // [mlp2]; none for cls
    float g_bias = 0, g_bn_scale = 1, g_bn_shift = 0;
};

// Folds the batch norms into the convolutions and packs every matrix into `store`.
OodHeadWeights make_ood_head_weights(OodHeadParams p, LayerStore& store);
OodHeadWeights load_ood_head(const WeightsFile& f, const ExotConfig& cfg, LayerStore& store);
// Precision int8: the head's two convolutions (reduce) to int8 weights, nothing else; the input
// gradient keeps its own fp32 weights. A head without reduce is left as it is, and so is every
// head at a kernel level with 7-bit weights (AVX2).
void convert_ood_head_convs_to_int8(OodHeadWeights& w);

// The head's forward as its own graph: x is copied into the graph's input buffer, so the
// same graph runs on the feature and on its perturbed copy.
class OodHead {
public:
    // k: the GEMM-based kernels its nodes call (graph_ops.h).
    explicit OodHead(const OodHeadWeights& w, const GemmKernelSet& k = our_gemm_kernels());

    // x: [in_size, in_size, in_channels], or [in_channels] without reduce (weights().input_count()).
    void forward(const float* x);

    const OodHeadWeights& weights() const { return w_; }
    const float* input() const { return input_.data(); }
    const float* h() const { return h_.data(); }        // [classes]
    const float* f() const { return f_.data(); }        // h / g (cls: the logits)
    float g() const { return g_; }                      // cls: 1 (it has no g, f = h)
    float g_logit() const { return g_logit_; }          // after the batch norm, before the sigmoid
    const float* feat() { return graph_.data(u_); }     // u = relu(fc2_out), what h and g read
    const float* feat_norm() const { return feat_norm_.data(); }   // cos: n(u)
    // Activations of the last forward, for the backward and the parity dumps.
    // Without reduce these three are null.
    const float* conv1_out() { return a1_ < 0 ? nullptr : graph_.data(a1_); }   // before the ReLU, [in/2, in/2, reduce]
    const float* reduce_out() { return a2_ < 0 ? nullptr : graph_.data(a2_); }  // [in/2, in/2, reduce]
    const float* pooled() { return pooled_ < 0 ? nullptr : graph_.data(pooled_); }   // [reduce]
    const float* fc1_out() { return graph_.data(z1_); }       // before its ReLU
    const float* fc2_out() { return graph_.data(z2_); }       // before its ReLU
    Graph& graph() { return graph_; }

private:
    const OodHeadWeights& w_;
    Graph graph_{"ood_head"};
    std::vector<float> input_, h_, f_, feat_norm_;
    float g_ = 1, g_logit_ = 0;
    ValueId a1_ = -1, a2_ = -1, pooled_ = -1, z1_ = -1, z2_ = -1, u_ = -1;
};

}  // namespace exot
