// Adding kernel calls to a graph: each helper creates the output value (and any scratch),
// counts the multiply-accumulates, and registers a node that calls one kernel. GEMMs and
// convolutions call the set k (ours, or the benchmark's baseline) the node was built with.
#pragma once

#include <cstdint>
#include <string>

#include "engine/graph.h"
#include "kernels/conv/conv2d.h"
#include "kernels/conv/gemm_kernel_set.h"
#include "kernels/gemm/gemm.h"

namespace exot {

struct FeatureMap {
    ValueId id = -1;
    int h = 0, w = 0, c = 0;
};

// conv (+ folded BN, bias) (+ residual) (+ relu), NHWC.
FeatureMap add_conv(Graph& g, const GemmKernelSet& k, const std::string& name, const Conv2dLayer& conv, const FeatureMap& in,
                    bool relu, ValueId residual = -1);

// Two 1x1 stride-1 convolutions in a row with int8 weights, a = relu(conv_a(in) + residual)
// kept (written over the residual) and b = relu(conv_b(a)): a bottleneck's conv3 and the next
// one's conv1. By blocks of pixels, both products of a block on one thread, so b reads a's rows
// back from L2 rather than memory; per element the same arithmetic as two add_conv nodes.
struct FeatureMapPair {
    FeatureMap a, b;
};
bool pointwise_pair_fusable(const GemmKernelSet& k, const Conv2dLayer& a, const Conv2dLayer& b, const FeatureMap& in);
FeatureMapPair add_pointwise_pair(Graph& g, const std::string& name, const Conv2dLayer& conv_a, const FeatureMap& in,
                                  ValueId residual, const std::string& name_b, const Conv2dLayer& conv_b);

// out[rows, N] = in[rows, K] (row stride lda) * W^T + bias (+ residual) (+ relu).
// in_offset/lda let a node read a row range or column block of a larger value.
ValueId add_linear(Graph& g, const GemmKernelSet& k, const std::string& name, const PackedMatrix& w, const float* bias, ValueId in,
                   int64_t rows, int64_t lda = -1, int64_t in_row_offset = 0, bool relu = false,
                   ValueId residual = -1);

// out = a + b (same shape).
ValueId add_sum(Graph& g, const std::string& name, ValueId a, ValueId b);

// out = LayerNorm(x (+ residual)).
ValueId add_layer_norm(Graph& g, const std::string& name, ValueId x, const float* gamma, const float* beta,
                       float eps = 1e-5f);

}  // namespace exot
