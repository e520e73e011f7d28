#include "tracker/model/transformer.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "engine/scratch.h"
#include "engine/thread_pool.h"
#include "kernels/attention/attention.h"
#include "kernels/attention/attention_int8.h"
#include "kernels/gemm/gemm_int8.h"
#include "kernels/ops/elementwise.h"
#include "kernels/ops/layer_norm.h"
#include "tracker/model/graph_ops.h"
#include "weights_format/weights_file.h"

namespace exot {
namespace {

// Rows [row0, row0 + rows) of a [*, d] matrix, packed as a GEMM operand.
const PackedMatrix* pack_rows(LayerStore& st, const float* w, int64_t row0, int64_t rows, int64_t d) {
    return st.add(pack_weights(w + row0 * d, rows, d, d));
}

AttentionWeights load_attention(const WeightsFile& f, LayerStore& st, const std::string& p, int64_t d, bool qk_packed) {
    AttentionWeights a;
    const float* w = tensor_f32(f, p + ".in_proj_weight", 3 * d * d);
    const float* b = tensor_f32(f, p + ".in_proj_bias", 3 * d);
    if (qk_packed) {
        a.qk = pack_rows(st, w, 0, 2 * d, d);
        a.qk_bias = b;
    } else {
        a.q = pack_rows(st, w, 0, d, d);
        a.q_bias = b;
    }
    a.v = pack_rows(st, w, 2 * d, d, d);
    a.v_bias = b + 2 * d;
    a.out = st.add(pack_weights(tensor_f32(f, p + ".out_proj.weight", d * d), d, d, d));
    a.out_bias = tensor_f32(f, p + ".out_proj.bias", d);
    return a;
}

FeedForwardWeights load_ffn(const WeightsFile& f, LayerStore& st, const std::string& p, int64_t d, int64_t ff) {
    FeedForwardWeights r;
    r.w1 = st.add(pack_weights(tensor_f32(f, p + ".linear1.weight", ff * d), ff, d, d));
    r.b1 = tensor_f32(f, p + ".linear1.bias", ff);
    r.w2 = st.add(pack_weights(tensor_f32(f, p + ".linear2.weight", d * ff), d, ff, ff));
    r.b2 = tensor_f32(f, p + ".linear2.bias", d);
    return r;
}

NormWeights load_norm(const WeightsFile& f, const std::string& p, int64_t d) {
    return {tensor_f32(f, p + ".weight", d), tensor_f32(f, p + ".bias", d)};
}

// Multi-head attention node: out[L, d] from q/k/v column blocks of larger values.
ValueId add_attention(Graph& g, const std::string& name, const Transformer& t, int64_t L, int64_t S, ValueId q,
                      int64_t q_col, int64_t ldq, ValueId k, int64_t k_col, int64_t ldk, ValueId v, int64_t v_col,
                      int64_t ldv, const uint8_t* mask) {
    const int64_t d = t.d;
    const ValueId out = g.value(name, Shape{L, d});
    const int heads = t.heads, hd = static_cast<int>(d / t.heads);
    const float scale = 1.0f / std::sqrt(static_cast<float>(hd));
    Graph* gp = &g;
    std::vector<ValueId> in{q};
    if (k != q) in.push_back(k);
    if (v != q && v != k) in.push_back(v);
    const auto run = t.int8_attention ? attention_int8 : attention;
    g.add_node(name, "attention", in, {out}, 2.0 * L * S * d, [=] {
        run(L, S, heads, hd, gp->data(q) + q_col, ldq, gp->data(k) + k_col, ldk, gp->data(v) + v_col, ldv, mask,
                  scale, gp->data(out), d);
    });
    return out;
}

}  // namespace

// Query rows per task of the fused int8 encoder tail (add_encoder_tail_int8): a block's hidden
// rows (kTailRows x ff fp32, 229 KB at ff = 2048) stay in the worker's L2 between the
// feed-forward's two products. 14, 28 and 56 measured the same quiet frame (within noise); with
// one core busy, 28 (19 tasks a layer) measured 1.34-1.38x the quiet frame, 56 1.36-1.45x.
constexpr int64_t kTailRows = 28;
// nn.LayerNorm's default, as add_layer_norm's.
constexpr float kLayerNormEps = 1e-5f;

// An encoder layer after its attention, for int8 weights: norm2(x1 + linear2(relu(linear1(x1))))
// with x1 = norm1(src + out_proj(att)), by blocks of rows, every step of a block on one thread,
// so no intermediate (the 528 x 2048 hidden rows above all) goes out to memory and back; the
// layer norms and the products are per row, so per element the arithmetic of separate nodes.
ValueId add_encoder_tail_int8(Graph& g, const std::string& name, const EncoderLayer& e, ValueId att, ValueId src,
                              int64_t L) {
    const PackedInt8* wo = e.attn.out->int8();
    const PackedInt8* w1 = e.ffn.w1->int8();
    const PackedInt8* w2 = e.ffn.w2->int8();
    const int64_t d = w2->n, ff = w1->n;
    const ValueId out = g.value(name, Shape{L, d});
    const EncoderLayer* layer = &e;
    Graph* gp = &g;
    g.add_node(name, "gemm", {att, src}, {out}, double(L) * double(d) * (double(d) + 2.0 * double(ff)), [=] {
        const float* a = gp->data(att);
        const float* s = gp->data(src);
        float* o = gp->data(out);
        const int64_t blocks = (L + kTailRows - 1) / kTailRows;
        current_pool().parallel_for(blocks, [&](int64_t b, int) {
            const int64_t r0 = b * kTailRows, rows = std::min(kTailRows, L - r0);
            thread_local ScratchBuffer sum_buf, x1_buf, hidden_buf;
            float* sum = sum_buf.get<float>(static_cast<size_t>(kTailRows * d));
            float* x1 = x1_buf.get<float>(static_cast<size_t>(kTailRows * d));
            float* hidden = hidden_buf.get<float>(static_cast<size_t>(kTailRows * ff));
            // Inside a pool task the kernels below run on this thread only.
            GemmEpilogue eo;
            eo.bias = layer->attn.out_bias;
            eo.residual = s + r0 * d;
            eo.ldr = d;
            eo.residual_after_sum = true;   // x + linear(x) as PyTorch rounds it
            gemm_int8_packed(rows, a + r0 * d, d, *wo, sum, d, eo, false);
            layer_norm(rows, d, sum, nullptr, layer->norm1.gamma, layer->norm1.beta, kLayerNormEps, x1);
            GemmEpilogue e1;
            e1.bias = layer->ffn.b1;
            e1.relu = true;
            gemm_int8_packed(rows, x1, d, *w1, hidden, ff, e1, false);
            GemmEpilogue e2;
            e2.bias = layer->ffn.b2;
            e2.residual = x1;
            e2.ldr = d;
            e2.residual_after_sum = true;
            gemm_int8_packed(rows, hidden, ff, *w2, sum, d, e2, false);
            layer_norm(rows, d, sum, nullptr, layer->norm2.gamma, layer->norm2.beta, kLayerNormEps, o + r0 * d);
        });
    });
    return out;
}

Transformer load_transformer(const WeightsFile& f, const ExotConfig& cfg, LayerStore& st) {
    Transformer t;
    const int64_t d = cfg.hidden_dim, ff = cfg.ffn_dim;
    t.d = cfg.hidden_dim;
    t.heads = cfg.num_heads;
    t.queries = cfg.num_queries;
    for (int i = 0; i < cfg.enc_layers; ++i) {
        const std::string p = "transformer.encoder.layers." + std::to_string(i);
        EncoderLayer e;
        e.attn = load_attention(f, st, p + ".self_attn", d, true);
        e.ffn = load_ffn(f, st, p, d, ff);
        e.norm1 = load_norm(f, p + ".norm1", d);
        e.norm2 = load_norm(f, p + ".norm2", d);
        t.encoder.push_back(e);
    }
    const int64_t nl = cfg.dec_layers;
    std::vector<float> keys(static_cast<size_t>(nl * d * d)), values(keys.size());
    std::vector<float> key_bias(static_cast<size_t>(nl * d)), value_bias(key_bias.size());
    for (int i = 0; i < cfg.dec_layers; ++i) {
        const std::string p = "transformer.decoder.layers." + std::to_string(i);
        DecoderLayer l;
        l.self_attn = load_attention(f, st, p + ".self_attn", d, true);
        l.cross_attn = load_attention(f, st, p + ".multihead_attn", d, false);
        const float* w = tensor_f32(f, p + ".multihead_attn.in_proj_weight", 3 * d * d);
        const float* b = tensor_f32(f, p + ".multihead_attn.in_proj_bias", 3 * d);
        std::memcpy(&keys[static_cast<size_t>(i * d * d)], w + d * d, sizeof(float) * d * d);
        std::memcpy(&values[static_cast<size_t>(i * d * d)], w + 2 * d * d, sizeof(float) * d * d);
        std::memcpy(&key_bias[static_cast<size_t>(i * d)], b + d, sizeof(float) * d);
        std::memcpy(&value_bias[static_cast<size_t>(i * d)], b + 2 * d, sizeof(float) * d);
        l.ffn = load_ffn(f, st, p, d, ff);
        l.norm1 = load_norm(f, p + ".norm1", d);
        l.norm2 = load_norm(f, p + ".norm2", d);
        l.norm3 = load_norm(f, p + ".norm3", d);
        t.decoder.push_back(l);
    }
    t.memory_keys = st.add(pack_weights(keys.data(), nl * d, d, d));
    t.memory_values = st.add(pack_weights(values.data(), nl * d, d, d));
    t.memory_keys_bias = st.add(std::move(key_bias));
    t.memory_values_bias = st.add(std::move(value_bias));
    t.query_embed = tensor_f32(f, "query_embed.weight", cfg.num_queries * d);
    t.decoder_norm = load_norm(f, "transformer.decoder.norm", d);
    return t;
}

ValueId add_encoder(Graph& g, const Transformer& t, ValueId src, ValueId pos, const uint8_t* mask, int64_t L,
                    const GemmKernelSet& k) {
    const int64_t d = t.d;
    for (size_t i = 0; i < t.encoder.size(); ++i) {
        const EncoderLayer& e = t.encoder[i];
        const std::string n = "encoder." + std::to_string(i);
        const ValueId qk_in = add_sum(g, n + ".src_pos", src, pos);
        const ValueId qk = add_linear(g, k, n + ".qk_proj", *e.attn.qk, e.attn.qk_bias, qk_in, L);
        const ValueId v = add_linear(g, k, n + ".v_proj", *e.attn.v, e.attn.v_bias, src, L);
        const ValueId att = add_attention(g, n + ".attention", t, L, L, qk, 0, 2 * d, qk, d, 2 * d, v, 0, d, mask);
        if (e.attn.out->int8() && e.ffn.w1->int8() && e.ffn.w2->int8()) {
            src = add_encoder_tail_int8(g, n + ".out_proj_ffn", e, att, src, L);
            continue;
        }
        const ValueId res1 = add_linear(g, k, n + ".out_proj", *e.attn.out, e.attn.out_bias, att, L, -1, 0, false, src);
        const ValueId x1 = add_layer_norm(g, n + ".norm1", res1, e.norm1.gamma, e.norm1.beta);
        const ValueId h = add_linear(g, k, n + ".linear1", *e.ffn.w1, e.ffn.b1, x1, L, -1, 0, true);
        const ValueId res2 = add_linear(g, k, n + ".linear2", *e.ffn.w2, e.ffn.b2, h, L, -1, 0, false, x1);
        src = add_layer_norm(g, n + ".norm2", res2, e.norm2.gamma, e.norm2.beta);
    }
    return src;
}

ValueId add_decoder(Graph& g, const Transformer& t, ValueId memory, ValueId pos, const uint8_t* mask, int64_t L,
                    const GemmKernelSet& k) {
    const int64_t d = t.d, nq = t.queries, nl = static_cast<int64_t>(t.decoder.size());
    Graph* gp = &g;
    // Keys and values of every layer's cross-attention at once: [L, nl*d] each.
    const ValueId mem_pos = add_sum(g, "decoder.memory_pos", memory, pos);
    const ValueId keys = add_linear(g, k, "decoder.memory_keys", *t.memory_keys, t.memory_keys_bias, mem_pos, L);
    const ValueId values = add_linear(g, k, "decoder.memory_values", *t.memory_values, t.memory_values_bias, memory, L);
    const ValueId qpos = g.value("decoder.query_pos", Shape{nq, d});
    ValueId tgt = g.value("decoder.tgt0", Shape{nq, d});
    const float* qe = t.query_embed;
    g.add_node("decoder.init", "copy", {}, {qpos, tgt}, 0, [=] {
        std::memcpy(gp->data(qpos), qe, sizeof(float) * nq * d);
        std::memset(gp->data(tgt), 0, sizeof(float) * nq * d);
    });
    for (int64_t i = 0; i < nl; ++i) {
        const DecoderLayer& l = t.decoder[static_cast<size_t>(i)];
        const std::string n = "decoder." + std::to_string(i);
        // self-attention among the queries
        const ValueId q_in = add_sum(g, n + ".tgt_pos", tgt, qpos);
        const ValueId qk = add_linear(g, k, n + ".self_qk_proj", *l.self_attn.qk, l.self_attn.qk_bias, q_in, nq);
        const ValueId v = add_linear(g, k, n + ".self_v_proj", *l.self_attn.v, l.self_attn.v_bias, tgt, nq);
        const ValueId sa = add_attention(g, n + ".self_attention", t, nq, nq, qk, 0, 2 * d, qk, d, 2 * d, v, 0, d, nullptr);
        const ValueId r1 = add_linear(g, k, n + ".self_out_proj", *l.self_attn.out, l.self_attn.out_bias, sa, nq, -1, 0, false, tgt);
        const ValueId t1 = add_layer_norm(g, n + ".norm1", r1, l.norm1.gamma, l.norm1.beta);
        // cross-attention to the encoder memory
        const ValueId q2_in = add_sum(g, n + ".tgt_pos2", t1, qpos);
        const ValueId q2 = add_linear(g, k, n + ".cross_q_proj", *l.cross_attn.q, l.cross_attn.q_bias, q2_in, nq);
        const ValueId ca = add_attention(g, n + ".cross_attention", t, nq, L, q2, 0, d, keys, i * d, nl * d, values, i * d,
                                         nl * d, mask);
        const ValueId r2 = add_linear(g, k, n + ".cross_out_proj", *l.cross_attn.out, l.cross_attn.out_bias, ca, nq, -1, 0, false, t1);
        const ValueId t2 = add_layer_norm(g, n + ".norm2", r2, l.norm2.gamma, l.norm2.beta);
        const ValueId h = add_linear(g, k, n + ".linear1", *l.ffn.w1, l.ffn.b1, t2, nq, -1, 0, true);
        const ValueId r3 = add_linear(g, k, n + ".linear2", *l.ffn.w2, l.ffn.b2, h, nq, -1, 0, false, t2);
        tgt = add_layer_norm(g, n + ".norm3", r3, l.norm3.gamma, l.norm3.beta);
    }
    return add_layer_norm(g, "decoder.norm", tgt, t.decoder_norm.gamma, t.decoder_norm.beta);
}

}  // namespace exot
