// The DETR/STARK transformer, post-norm: encoder layers over the concatenated template and
// search tokens (q = k = src + pos, v = src), decoder layers with learned queries (tgt starts
// at 0; cross-attention keys are memory + pos), and the decoder's final layer norm.
//
// The cross-attention key and value projections of all decoder layers read the same memory,
// so they are stacked into one wide GEMM each instead of one per layer.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/graph.h"
#include "kernels/conv/gemm_kernel_set.h"
#include "tracker/model/layer_store.h"
#include "tracker/model/model_config.h"

namespace exot {

class WeightsFile;

struct AttentionWeights {
    const PackedMatrix* qk = nullptr;  // [2d <- d]: query and key projections side by side
    const float* qk_bias = nullptr;
    const PackedMatrix* q = nullptr;   // [d <- d] query only (decoder cross-attention)
    const float* q_bias = nullptr;
    const PackedMatrix* v = nullptr;
    const float* v_bias = nullptr;
    const PackedMatrix* out = nullptr;
    const float* out_bias = nullptr;
};

struct FeedForwardWeights {
    const PackedMatrix* w1 = nullptr;
    const float* b1 = nullptr;
    const PackedMatrix* w2 = nullptr;
    const float* b2 = nullptr;
};

struct NormWeights {
    const float* gamma = nullptr;
    const float* beta = nullptr;
};

struct EncoderLayer {
    AttentionWeights attn;
    FeedForwardWeights ffn;
    NormWeights norm1, norm2;
};

struct DecoderLayer {
    AttentionWeights self_attn, cross_attn;  // cross_attn.qk/v unused: see Transformer::memory_*
    FeedForwardWeights ffn;
    NormWeights norm1, norm2, norm3;
};

struct Transformer {
    int d = 0, heads = 0, queries = 0;
    std::vector<EncoderLayer> encoder;
    std::vector<DecoderLayer> decoder;
    const PackedMatrix* memory_keys = nullptr;    // [layers*d <- d], all decoder layers' key projections
    const float* memory_keys_bias = nullptr;
    const PackedMatrix* memory_values = nullptr;  // likewise for values
    const float* memory_values_bias = nullptr;
    const float* query_embed = nullptr;           // [queries, d]
    NormWeights decoder_norm;
    // Precision int8: the attention products run on the int8 GEMM (kernels/attention/attention_int8.h).
    bool int8_attention = false;
};

Transformer load_transformer(const WeightsFile& f, const ExotConfig& cfg, LayerStore& store);

// src, pos: [L, d]; key_padding_mask: L bytes (nonzero = padding), read when the node runs.
// An encoder layer after its attention output att, for int8 weights (all three matrices int8):
// norm2(x1 + ffn(x1)) with x1 = norm1(src + out_proj(att)), as one node by blocks of rows
// (add_encoder uses it at precision int8; the same bytes as the separate nodes).
ValueId add_encoder_tail_int8(Graph& g, const std::string& name, const EncoderLayer& e, ValueId att, ValueId src,
                              int64_t L);

ValueId add_encoder(Graph& g, const Transformer& t, ValueId src, ValueId pos, const uint8_t* key_padding_mask,
                    int64_t L, const GemmKernelSet& k = our_gemm_kernels());
// Returns hs [queries, d] after the decoder's final norm.
ValueId add_decoder(Graph& g, const Transformer& t, ValueId memory, ValueId pos, const uint8_t* key_padding_mask,
                    int64_t L, const GemmKernelSet& k = our_gemm_kernels());

}  // namespace exot
