#include "kernels/attention/attention.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/scratch.h"
#include "engine/tensor.h"
#include "engine/thread_pool.h"
#include "kernels/ops/x86/ops_x86.h"

namespace exot {
namespace {

// Below this many query rows a tile of queries wastes most of its lanes: go row by row
// (the decoder's cross-attention has L = 1).
constexpr int64_t kRowPathMaxL = 8;
// Query rows per tile of the portable body.
constexpr int kPortableTileRows = 16;

// This thread's scratch for one tile or row (pool workers live for the whole program).
float* thread_scratch(size_t floats) {
    thread_local ScratchBuffer buf;
    return buf.get<float>(floats);
}

size_t portable_scratch_floats(const AttentionArgs& a) {
    return size_t(a.head_dim) * kPortableTileRows + size_t(a.S) * kPortableTileRows + kPortableTileRows +
           size_t(a.head_dim) + size_t(a.S) + 64;
}

// The tile algorithm of attention_simd.h in plain loops (the inner loops over the tile's rows
// are what a compiler vectorises for the baseline ISA).
void attention_tile_portable(const AttentionArgs& a, int head, int64_t row0, float* scratch) {
    constexpr int M = kPortableTileRows;
    const int hd = a.head_dim;
    const int64_t S = a.S;
    const int rows = int(std::min<int64_t>(M, a.L - row0));
    float* qt = scratch;
    float* p = qt + size_t(hd) * M;
    float* inv = p + size_t(S) * M;
    const float* q = a.q + row0 * a.ldq + int64_t(head) * hd;
    for (int d = 0; d < hd; ++d)
        for (int i = 0; i < M; ++i) qt[d * M + i] = i < rows ? q[i * a.ldq + d] / a.q_divisor : 0.0f;

    float m[M];
    for (int i = 0; i < M; ++i) m[i] = -INFINITY;
    const float* k = a.k + int64_t(head) * hd;
    for (int64_t s = 0; s < S; ++s) {
        float acc[M] = {};
        const float* ks = k + s * a.ldk;
        for (int d = 0; d < hd; ++d) {
            const float kv = ks[d];
            for (int i = 0; i < M; ++i) acc[i] += kv * qt[d * M + i];
        }
        for (int i = 0; i < M; ++i) {
            p[s * M + i] = acc[i] + a.key_bias[s];
            m[i] = std::max(m[i], p[s * M + i]);
        }
    }
    float sum[M] = {};
    for (int i = 0; i < M; ++i)
        if (m[i] == -INFINITY) m[i] = 0.0f;   // all keys masked: every weight becomes 0
    for (int64_t s = 0; s < S; ++s)
        for (int i = 0; i < M; ++i) {
            p[s * M + i] = std::exp(p[s * M + i] - m[i]);
            sum[i] += p[s * M + i];
        }
    for (int i = 0; i < M; ++i) inv[i] = sum[i] > 0.0f ? 1.0f / sum[i] : 0.0f;

    const float* v = a.v + int64_t(head) * hd;
    for (int i = 0; i < rows; ++i) {
        float* o = a.out + (row0 + i) * a.ldo + int64_t(head) * hd;
        std::fill(o, o + hd, 0.0f);
        for (int64_t s = 0; s < S; ++s) {
            const float w = p[s * M + i];
            const float* vs = v + s * a.ldv;
            for (int d = 0; d < hd; ++d) o[d] += w * vs[d];
        }
        for (int d = 0; d < hd; ++d) o[d] *= inv[i];
    }
}

void attention_row_portable(const AttentionArgs& a, int head, int64_t row, float* scratch) {
    const int hd = a.head_dim;
    const int64_t S = a.S;
    float* qs = scratch;
    float* w = qs + hd;
    const float* q = a.q + row * a.ldq + int64_t(head) * hd;
    float* o = a.out + row * a.ldo + int64_t(head) * hd;
    for (int d = 0; d < hd; ++d) qs[d] = q[d] / a.q_divisor;
    const float* k = a.k + int64_t(head) * hd;
    float m = -INFINITY;
    for (int64_t s = 0; s < S; ++s) {
        float acc = 0.0f;
        for (int d = 0; d < hd; ++d) acc += qs[d] * k[s * a.ldk + d];
        w[s] = acc + a.key_bias[s];
        m = std::max(m, w[s]);
    }
    std::fill(o, o + hd, 0.0f);
    if (m == -INFINITY) return;
    float sum = 0.0f;
    for (int64_t s = 0; s < S; ++s) {
        w[s] = std::exp(w[s] - m);
        sum += w[s];
    }
    const float* v = a.v + int64_t(head) * hd;
    for (int64_t s = 0; s < S; ++s)
        for (int d = 0; d < hd; ++d) o[d] += w[s] * v[s * a.ldv + d];
    const float inv = 1.0f / sum;
    for (int d = 0; d < hd; ++d) o[d] *= inv;
}

}  // namespace

void attention_check_args(int64_t L, int64_t S, int heads, int head_dim, const float* q, int64_t ldq, const float* k,
                          int64_t ldk, const float* v, int64_t ldv, const float* out, int64_t ldo, const char* op) {
    auto fail = [&](const char* what) { throw std::invalid_argument(std::string(op) + ": " + what); };
    if (L < 0 || S < 0) fail("L and S must be >= 0");
    if (heads <= 0 || head_dim <= 0) fail("heads and head_dim must be positive");
    const int64_t width = int64_t(heads) * head_dim;
    if (L > 0 && (!q || !out || ldq < width || ldo < width)) fail("q/out missing or their row stride < heads*head_dim");
    if (L > 0 && S > 0 && (!k || !v || ldk < width || ldv < width))
        fail("k/v missing or their row stride < heads*head_dim");
}

void attention(int64_t L, int64_t S, int heads, int head_dim, const float* q, int64_t ldq, const float* k,
               int64_t ldk, const float* v, int64_t ldv, const uint8_t* key_padding_mask, float scale, float* out,
               int64_t ldo) {
    attention_check_args(L, S, heads, head_dim, q, ldq, k, ldk, v, ldv, out, ldo, "attention");
    if (L == 0) return;

    // The mask as an additive bias row: adding -inf is how PyTorch applies a padding mask.
    thread_local std::vector<float> key_bias;
    key_bias.assign(static_cast<size_t>(S), 0.0f);
    if (key_padding_mask)
        for (int64_t s = 0; s < S; ++s)
            if (key_padding_mask[s]) key_bias[size_t(s)] = -INFINITY;

    AttentionArgs a;
    a.L = L;
    a.S = S;
    a.heads = heads;
    a.head_dim = head_dim;
    a.q = q;
    a.ldq = ldq;
    a.k = k;
    a.ldk = ldk;
    a.v = v;
    a.ldv = ldv;
    a.key_bias = key_bias.data();
    a.scale = scale;
    a.q_divisor = 1.0f / scale;
    a.out = out;
    a.ldo = ldo;

    using TileFn = void (*)(const AttentionArgs&, int, int64_t, float*);
    using PackFn = void (*)(const AttentionArgs&, int, float*);
    TileFn tile = attention_tile_portable, row = attention_row_portable;
    PackFn pack = nullptr;   // the portable tile reads K and V in place
    int tile_rows = kPortableTileRows;
    size_t scratch = portable_scratch_floats(a), packed_head = 0;
    switch (active_isa()) {
        case Isa::Avx512:
            tile = x86::avx512::attention_tile;
            row = x86::avx512::attention_row;
            pack = x86::avx512::attention_pack_head;
            tile_rows = x86::avx512::attention_tile_rows();
            scratch = x86::avx512::attention_scratch_floats(a);
            packed_head = x86::avx512::attention_packed_head_floats(a);
            break;
        case Isa::Avx2:
            tile = x86::avx2::attention_tile;
            row = x86::avx2::attention_row;
            pack = x86::avx2::attention_pack_head;
            tile_rows = x86::avx2::attention_tile_rows();
            scratch = x86::avx2::attention_scratch_floats(a);
            packed_head = x86::avx2::attention_packed_head_floats(a);
            break;
        default: break;
    }
    ThreadPool& pool = current_pool();

    if (L < kRowPathMaxL) {
        pool.parallel_for(int64_t(heads) * L, [&](int64_t t, int) {
            row(a, int(t / L), t % L, thread_scratch(scratch));
        });
        return;
    }
    if (pack) {
        // Every query tile of a head reads the same K and V: pack them once per head first.
        thread_local ScratchBuffer packed;
        float* dst = packed.get<float>(packed_head * size_t(heads));
        pool.parallel_for(heads, [&](int64_t h, int) { pack(a, int(h), dst + size_t(h) * packed_head); });
        a.packed = dst;
    }
    const int64_t tiles = (L + tile_rows - 1) / tile_rows;
    pool.parallel_for(int64_t(heads) * tiles, [&](int64_t t, int) {
        tile(a, int(t / tiles), (t % tiles) * tile_rows, thread_scratch(scratch));
    });
}

void attention_reference(int64_t L, int64_t S, int heads, int head_dim, const float* q, int64_t ldq,
                         const float* k, int64_t ldk, const float* v, int64_t ldv, const uint8_t* key_padding_mask,
                         float scale, float* out, int64_t ldo) {
    attention_check_args(L, S, heads, head_dim, q, ldq, k, ldk, v, ldv, out, ldo, "attention_reference");
    std::vector<double> score(static_cast<size_t>(S)), acc(static_cast<size_t>(head_dim));
    for (int h = 0; h < heads; ++h) {
        const int64_t c0 = int64_t(h) * head_dim;
        for (int64_t i = 0; i < L; ++i) {
            double m = -INFINITY;
            for (int64_t s = 0; s < S; ++s) {
                if (key_padding_mask && key_padding_mask[s]) {
                    score[size_t(s)] = -INFINITY;
                    continue;
                }
                double dot = 0.0;
                for (int d = 0; d < head_dim; ++d) dot += double(q[i * ldq + c0 + d]) * double(k[s * ldk + c0 + d]);
                score[size_t(s)] = double(scale) * dot;
                m = std::max(m, score[size_t(s)]);
            }
            std::fill(acc.begin(), acc.end(), 0.0);
            double sum = 0.0;
            if (m > -INFINITY) {
                for (int64_t s = 0; s < S; ++s) {
                    if (score[size_t(s)] == -INFINITY) continue;
                    const double w = std::exp(score[size_t(s)] - m);
                    sum += w;
                    for (int d = 0; d < head_dim; ++d) acc[size_t(d)] += w * double(v[s * ldv + c0 + d]);
                }
            }
            for (int d = 0; d < head_dim; ++d) out[i * ldo + c0 + d] = sum > 0.0 ? float(acc[size_t(d)] / sum) : 0.0f;
        }
    }
}

}  // namespace exot
