// Prepared weights of a model (packed GEMM operands, folded convolutions, bias and norm
// vectors) kept at stable addresses for the graph nodes that point into them.
#pragma once

#include <deque>
#include <string>
#include <unordered_set>
#include <vector>

#include "kernels/conv/conv2d.h"
#include "kernels/gemm/gemm.h"

namespace exot {

class WeightsFile;

struct LayerStore {
    std::deque<Conv2dLayer> convs;
    std::deque<Conv2dInputGrad> conv_grads;
    std::deque<PackedMatrix> matrices;
    std::deque<std::vector<float>> vectors;

    // Convolutions that precision int8 leaves in fp32 (see convert_to_int8).
    std::unordered_set<const Conv2dLayer*> int8_keeps_fp32;

    Conv2dLayer* add(Conv2dLayer c) { convs.push_back(std::move(c)); return &convs.back(); }
    PackedMatrix* add(PackedMatrix m) { matrices.push_back(std::move(m)); return &matrices.back(); }
    const float* add(std::vector<float> v) { vectors.push_back(std::move(v)); return vectors.back().data(); }
};

// Batch norm in inference form y = x * scale + shift, from PREFIX.{weight,bias,running_mean,running_var}:
// scale = weight / sqrt(running_var + eps), shift = bias - running_mean * scale (as FrozenBatchNorm2d).
struct FoldedBatchNorm {
    std::vector<float> scale, shift;
};
FoldedBatchNorm fold_batch_norm(const WeightsFile& f, const std::string& prefix, float eps = 1e-5f);

// The float32 data of a tensor, checked to hold `numel` values (the shapes were checked against
// the config at load; this guards the model code itself).
const float* tensor_f32(const WeightsFile& f, const std::string& name, int64_t numel);
std::vector<float> tensor_copy(const WeightsFile& f, const std::string& name, int64_t numel);

}  // namespace exot
