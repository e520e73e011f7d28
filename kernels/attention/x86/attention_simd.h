// Fused multi-head attention bodies over a vector-ops struct V (see ops_simd.h), instantiated in
// attention_avx2.cpp and attention_avx512.cpp.
//
// Tile path (L >= 8): a tile is M = 2 vectors of query rows of one head. Scores are kept
// transposed, P[s][i] for key s and tile row i, so that:
//   - Q.K^T broadcasts one K element against a vector of M queries (the tile's Q^T, pre-scaled);
//   - the softmax over keys is vertical: max and sum are lane-wise vector ops over s;
//   - P.V broadcasts P[s][i] against rows of V, which are head_dim-wide vectors.
// K and V of each head are first packed once per call (PackedHead) and shared by all tiles.
// The M x S block lives in per-worker scratch; the L x S matrix is never formed.
//
// Row path (L < 8, the decoder's cross-attention): one query row against K and V in place,
// with dot products along head_dim.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "kernels/ops/x86/ops_simd.h"
#include "kernels/ops/x86/ops_x86.h"

namespace exot {
namespace x86 {

template <class V>
struct AttentionTile {
    static constexpr int W = V::kWidth;
    static constexpr int M = 2 * W;   // query rows per tile
    static constexpr int kKeyBlock = V::kScoreKeys;   // keys per Q.K^T register tile
};

// Scores of one block of R keys against the tile, from the block's packed K (kb[d*R + r]):
// p[r*M + i] = sum_d kb[d*R + r] * qt[d*M + i] + bias[r] for the `valid` first keys.
// mx[M] carries the running per-row maximum through memory: held in registers across the
// loop it would push an accumulator out of the 16 ymm registers on AVX2.
template <class V, int R>
inline void tile_scores(const float* qt, int hd, const float* kb, const float* bias, int valid, float* p,
                        float* mx) {
    using T = typename V::T;
    constexpr int W = V::kWidth, M = 2 * W;
    T a0[R], a1[R];
    #pragma GCC unroll 16
    for (int r = 0; r < R; ++r) a0[r] = a1[r] = V::zero();
    for (int d = 0; d < hd; ++d) {
        const T q0 = V::load(qt + d * M), q1 = V::load(qt + d * M + W);
        const float* kd = kb + d * R;
        #pragma GCC unroll 16
        for (int r = 0; r < R; ++r) {
            const T b = V::set1(kd[r]);
            a0[r] = V::fmadd(b, q0, a0[r]);
            a1[r] = V::fmadd(b, q1, a1[r]);
        }
    }
    T m0 = V::load(mx), m1 = V::load(mx + W);
    // Fully unrolled with a per-key test (not a loop bound) so the accumulators stay in registers.
    #pragma GCC unroll 16
    for (int r = 0; r < R; ++r) {
        if (r >= valid) continue;
        const T b = V::set1(bias[r]);
        const T s0 = V::add(a0[r], b), s1 = V::add(a1[r], b);
        V::store(p + r * M, s0);
        V::store(p + r * M + W, s1);
        m0 = V::max(m0, s0);
        m1 = V::max(m1, s1);
    }
    V::store(mx, m0);
    V::store(mx + W, m1);
}

// out[i*ldo + c] = inv[i] * sum_s p[s*ldp + i] * v[s*ldv + c] for MR rows and NV vectors of
// columns, the last holding last_cols (1..W) columns.
template <class V, int MR, int NV>
inline void weighted_values(const float* p, int64_t ldp, int64_t S, const float* v, int64_t ldv, int last_cols,
                            const float* inv, float* out, int64_t ldo) {
    using T = typename V::T;
    constexpr int W = V::kWidth;
    T acc[MR][NV];
    #pragma GCC unroll 16
    for (int i = 0; i < MR; ++i)
        #pragma GCC unroll 16
        for (int j = 0; j < NV; ++j) acc[i][j] = V::zero();
    for (int64_t s = 0; s < S; ++s) {
        const float* vs = v + s * ldv;
        const float* ps = p + s * ldp;
        T vv[NV];
        #pragma GCC unroll 16
        for (int j = 0; j < NV - 1; ++j) vv[j] = V::load(vs + j * W);
        vv[NV - 1] = V::load_partial(vs + (NV - 1) * W, last_cols);
        #pragma GCC unroll 16
        for (int i = 0; i < MR; ++i) {
            const T b = V::set1(ps[i]);
            #pragma GCC unroll 16
            for (int j = 0; j < NV; ++j) acc[i][j] = V::fmadd(b, vv[j], acc[i][j]);
        }
    }
    #pragma GCC unroll 16
    for (int i = 0; i < MR; ++i) {
        const T sc = V::set1(inv[i]);
        float* o = out + i * ldo;
        #pragma GCC unroll 16
        for (int j = 0; j < NV - 1; ++j) V::store(o + j * W, V::mul(acc[i][j], sc));
        V::store_partial(o + (NV - 1) * W, V::mul(acc[i][NV - 1], sc), last_cols);
    }
}

// `rows` < MR rows: the largest instantiation that matches.
template <class V, int MR, int NV>
inline void weighted_values_tail(int rows, const float* p, int64_t ldp, int64_t S, const float* v, int64_t ldv,
                                 int last_cols, const float* inv, float* out, int64_t ldo) {
    if (rows == MR) {
        weighted_values<V, MR, NV>(p, ldp, S, v, ldv, last_cols, inv, out, ldo);
    } else if constexpr (MR > 1) {
        weighted_values_tail<V, MR - 1, NV>(rows, p, ldp, S, v, ldv, last_cols, inv, out, ldo);
    }
}

template <class V, int NV>
inline void weighted_values_rows(int rows, const float* p, int64_t ldp, int64_t S, const float* v, int64_t ldv,
                                 int last_cols, const float* inv, float* out, int64_t ldo) {
    constexpr int MR = std::min(16, std::max(1, V::kAccRegs / NV));
    int i = 0;
    for (; i + MR <= rows; i += MR)
        weighted_values<V, MR, NV>(p + i, ldp, S, v, ldv, last_cols, inv + i, out + i * ldo, ldo);
    if constexpr (MR > 1)
        if (i < rows)
            weighted_values_tail<V, MR - 1, NV>(rows - i, p + i, ldp, S, v, ldv, last_cols, inv + i, out + i * ldo,
                                            ldo);
}

// P.V for `rows` rows over all head_dim columns, in column blocks of at most kMaxColVecs vectors.
template <class V>
inline void weighted_values_all(int rows, const float* p, int64_t ldp, int64_t S, const float* v, int64_t ldv,
                                int hd, const float* inv, float* out, int64_t ldo) {
    constexpr int W = V::kWidth, BW = V::kMaxColVecs * W;
    for (int c = 0; c < hd; c += BW) {
        const int cols = std::min(BW, hd - c);
        const int nv = (cols + W - 1) / W;
        const int last = cols - (nv - 1) * W;
        switch (nv) {
            case 1: weighted_values_rows<V, 1>(rows, p, ldp, S, v + c, ldv, last, inv, out + c, ldo); break;
            case 2: weighted_values_rows<V, 2>(rows, p, ldp, S, v + c, ldv, last, inv, out + c, ldo); break;
            case 3:
                if constexpr (V::kMaxColVecs >= 3)
                    weighted_values_rows<V, 3>(rows, p, ldp, S, v + c, ldv, last, inv, out + c, ldo);
                break;
            default:
                if constexpr (V::kMaxColVecs >= 4)
                    weighted_values_rows<V, 4>(rows, p, ldp, S, v + c, ldv, last, inv, out + c, ldo);
                break;
        }
    }
}

// acc[i*ldacc + c] += sum_s p[s*ldp + i] * v[s*ldv + c] for MR rows and NV full vectors of
// columns; v points into the packed, zero-padded V rows, acc is a row-major scratch block.
template <class V, int MR, int NV>
inline void accumulate_values(const float* p, int64_t ldp, int64_t n, const float* v, int64_t ldv, float* acc,
                              int64_t ldacc) {
    using T = typename V::T;
    constexpr int W = V::kWidth;
    T a[MR][NV];
    #pragma GCC unroll 16
    for (int i = 0; i < MR; ++i)
        #pragma GCC unroll 16
        for (int j = 0; j < NV; ++j) a[i][j] = V::load(acc + i * ldacc + j * W);
    for (int64_t s = 0; s < n; ++s) {
        const float* vs = v + s * ldv;
        const float* ps = p + s * ldp;
        T vv[NV];
        #pragma GCC unroll 16
        for (int j = 0; j < NV; ++j) vv[j] = V::load(vs + j * W);
        #pragma GCC unroll 16
        for (int i = 0; i < MR; ++i) {
            const T b = V::set1(ps[i]);
            #pragma GCC unroll 16
            for (int j = 0; j < NV; ++j) a[i][j] = V::fmadd(b, vv[j], a[i][j]);
        }
    }
    #pragma GCC unroll 16
    for (int i = 0; i < MR; ++i)
        #pragma GCC unroll 16
        for (int j = 0; j < NV; ++j) V::store(acc + i * ldacc + j * W, a[i][j]);
}

template <class V, int MR, int NV>
inline void accumulate_values_tail(int rows, const float* p, int64_t ldp, int64_t n, const float* v, int64_t ldv,
                                   float* acc, int64_t ldacc) {
    if (rows == MR) {
        accumulate_values<V, MR, NV>(p, ldp, n, v, ldv, acc, ldacc);
    } else if constexpr (MR > 1) {
        accumulate_values_tail<V, MR - 1, NV>(rows, p, ldp, n, v, ldv, acc, ldacc);
    }
}

template <class V, int NV>
inline void accumulate_values_rows(int rows, const float* p, int64_t ldp, int64_t n, const float* v, int64_t ldv,
                                   float* acc, int64_t ldacc) {
    constexpr int MR = std::min(16, std::max(1, V::kAccRegs / NV));
    int i = 0;
    for (; i + MR <= rows; i += MR) accumulate_values<V, MR, NV>(p + i, ldp, n, v, ldv, acc + i * ldacc, ldacc);
    if constexpr (MR > 1)
        if (i < rows) accumulate_values_tail<V, MR - 1, NV>(rows - i, p + i, ldp, n, v, ldv, acc + i * ldacc, ldacc);
}

// P.V walks the keys in chunks of this many, so that the chunk's P rows, its packed V rows
// and the tile's accumulators (M x head_dim) stay in L1 while every row block reuses them.
constexpr int kValueChunk = 64;

// static: this header is compiled with different ISA flags, so no shared out-of-line copy.
static inline int64_t round_up(int64_t x, int64_t m) { return (x + m - 1) / m * m; }

// Per-head packed K and V, written once per call and read by every query tile of the head:
//   K in blocks of kKeyBlock keys, kb[d*kKeyBlock + r] (zero keys pad the last block), so the
//   score kernel broadcasts consecutive floats;
//   V as [S, hdp] rows, hdp = head_dim rounded up to the vector width, zero padded, so P.V
//   loads full vectors from one contiguous stream.
// Reading K and V in place would fetch each head's slice from L2 once per tile, through a row
// stride (768 or 256 floats) that maps all rows onto a few L1 sets.
template <class V>
struct PackedHead {
    int64_t key_blocks, k_floats, hdp, total;
    explicit PackedHead(const AttentionArgs& a) {
        constexpr int KB = AttentionTile<V>::kKeyBlock;
        key_blocks = (a.S + KB - 1) / KB;
        k_floats = key_blocks * KB * a.head_dim;
        hdp = round_up(a.head_dim, V::kWidth);
        total = round_up(k_floats + a.S * hdp, 16);   // keeps every head's block 64-byte aligned
    }
};

template <class V>
size_t attention_packed_head_floats(const AttentionArgs& a) {
    return size_t(PackedHead<V>(a).total);
}

template <class V>
void attention_pack_head(const AttentionArgs& a, int head, float* dst) {
    constexpr int W = V::kWidth, KB = AttentionTile<V>::kKeyBlock;
    const PackedHead<V> ph(a);
    const int hd = a.head_dim;
    const float* k = a.k + int64_t(head) * hd;
    for (int64_t b = 0; b < ph.key_blocks; ++b) {
        float* kb = dst + b * KB * hd;
        for (int r = 0; r < KB; ++r) {
            const int64_t s = b * KB + r;
            if (s < a.S) {
                const float* ks = k + s * a.ldk;
                for (int d = 0; d < hd; ++d) kb[d * KB + r] = ks[d];
            } else {
                for (int d = 0; d < hd; ++d) kb[d * KB + r] = 0.0f;
            }
        }
    }
    const float* v = a.v + int64_t(head) * hd;
    float* vp = dst + ph.k_floats;
    for (int64_t s = 0; s < a.S; ++s) {
        const float* src = v + s * a.ldv;
        float* row = vp + s * ph.hdp;
        int c = 0;
        for (; c + W <= hd; c += W) V::store(row + c, V::load(src + c));
        if (c < hd) V::store(row + c, V::load_partial(src + c, hd - c));
    }
}

template <class V>
size_t attention_scratch_floats(const AttentionArgs& a) {
    constexpr int M = AttentionTile<V>::M;
    const size_t hdp = size_t(round_up(a.head_dim, V::kWidth));
    // Tile: Q^T (hd x M), P (S x M), inv (M), accumulators (M x hdp).
    // The row path needs less: q (hd), scores (S).
    return size_t(a.head_dim) * M + size_t(a.S) * M + M + M * hdp + 64;
}

// Query rows [row0, row0 + M) of one head; a.packed holds every head's PackedHead data.
template <class V>
void attention_tile(const AttentionArgs& a, int head, int64_t row0, float* scratch) {
    using T = typename V::T;
    constexpr int W = V::kWidth, M = AttentionTile<V>::M, KB = AttentionTile<V>::kKeyBlock;
    const int hd = a.head_dim;
    const int64_t S = a.S;
    const int rows = int(std::min<int64_t>(M, a.L - row0));
    const PackedHead<V> ph(a);
    const float* kpack = a.packed + size_t(head) * size_t(ph.total);
    const float* vpack = kpack + ph.k_floats;
    float* qt = scratch;                       // hd x M
    float* p = qt + size_t(hd) * M;            // S x M
    float* inv = p + size_t(S) * M;            // M
    float* acc = inv + M;                      // M x hdp

    // Q^T of the tile, scaled as PyTorch scales q before the product (q / sqrt(head_dim)); missing
    // rows are 0.
    const float* q = a.q + row0 * a.ldq + int64_t(head) * hd;
    for (int d = 0; d < hd; ++d) {
        float* dst = qt + d * M;
        for (int i = 0; i < rows; ++i) dst[i] = q[i * a.ldq + d] / a.q_divisor;
        for (int i = rows; i < M; ++i) dst[i] = 0.0f;
    }

    // Scores with the key mask applied, and the per-row maximum.
    float* mx = inv;   // the row maxima, until inv is computed
    V::store(mx, V::set1(-INFINITY));
    V::store(mx + W, V::set1(-INFINITY));
    for (int64_t b = 0; b < ph.key_blocks; ++b) {
        const int valid = int(std::min<int64_t>(KB, S - b * KB));
        tile_scores<V, KB>(qt, hd, kpack + b * KB * hd, a.key_bias + b * KB, valid, p + b * KB * M, mx);
    }

    // exp(score - max) in place and the row sums. A row whose keys are all masked has max
    // -inf; using 0 instead makes every exp 0, the sum 0 and the output row 0.
    const T m0 = V::replace_neg_inf(V::load(mx), 0.0f);
    const T m1 = V::replace_neg_inf(V::load(mx + W), 0.0f);
    T sum0 = V::zero(), sum1 = V::zero();
    int64_t s = 0;
    // Two keys per step: four independent exponentials in flight (the polynomial is one long
    // dependency chain); the sums still add the keys in order.
    for (; s + 2 <= S; s += 2) {
        float* ps = p + s * M;
        const T e0 = V::exp(V::sub(V::load(ps), m0));
        const T e1 = V::exp(V::sub(V::load(ps + W), m1));
        const T f0 = V::exp(V::sub(V::load(ps + M), m0));
        const T f1 = V::exp(V::sub(V::load(ps + M + W), m1));
        V::store(ps, e0);
        V::store(ps + W, e1);
        V::store(ps + M, f0);
        V::store(ps + M + W, f1);
        sum0 = V::add(V::add(sum0, e0), f0);
        sum1 = V::add(V::add(sum1, e1), f1);
    }
    for (; s < S; ++s) {
        float* ps = p + s * M;
        const T e0 = V::exp(V::sub(V::load(ps), m0));
        const T e1 = V::exp(V::sub(V::load(ps + W), m1));
        V::store(ps, e0);
        V::store(ps + W, e1);
        sum0 = V::add(sum0, e0);
        sum1 = V::add(sum1, e1);
    }
    V::store(inv, V::recip_or_zero(sum0));
    V::store(inv + W, V::recip_or_zero(sum1));

    // out = (exp-weights . V) / sum, one chunk of keys at a time.
    const int hdp = int(ph.hdp), BW = V::kMaxColVecs * W;
    std::fill(acc, acc + size_t(rows) * hdp, 0.0f);
    for (int64_t s0 = 0; s0 < S; s0 += kValueChunk) {
        const int n = int(std::min<int64_t>(kValueChunk, S - s0));
        const float* ps = p + s0 * M;
        const float* vc = vpack + s0 * hdp;
        for (int c = 0; c < hdp; c += BW) {
            switch (std::min(BW, hdp - c) / W) {
                case 1: accumulate_values_rows<V, 1>(rows, ps, M, n, vc + c, hdp, acc + c, hdp); break;
                case 2: accumulate_values_rows<V, 2>(rows, ps, M, n, vc + c, hdp, acc + c, hdp); break;
                case 3:
                    if constexpr (V::kMaxColVecs >= 3)
                        accumulate_values_rows<V, 3>(rows, ps, M, n, vc + c, hdp, acc + c, hdp);
                    break;
                default:
                    if constexpr (V::kMaxColVecs >= 4)
                        accumulate_values_rows<V, 4>(rows, ps, M, n, vc + c, hdp, acc + c, hdp);
                    break;
            }
        }
    }
    float* out = a.out + row0 * a.ldo + int64_t(head) * hd;
    for (int i = 0; i < rows; ++i) scale_row<V>(hd, acc + size_t(i) * hdp, inv[i], out + i * a.ldo);
}

// One query row of one head, reading K and V in place (no packing: each key is used once).
template <class V>
void attention_row(const AttentionArgs& a, int head, int64_t row, float* scratch) {
    using T = typename V::T;
    constexpr int W = V::kWidth;
    const int hd = a.head_dim;
    const int64_t S = a.S;
    float* qs = scratch;                                   // hd, scaled query
    float* sc = qs + ((hd + 15) / 16) * 16;                // S scores, then weights
    float* o = a.out + row * a.ldo + int64_t(head) * hd;
    const float* q = a.q + row * a.ldq + int64_t(head) * hd;
    for (int d = 0; d < hd; ++d) qs[d] = q[d] / a.q_divisor;
    const float* k = a.k + int64_t(head) * hd;
    const int full = hd / W * W, tail = hd - full;
    for (int64_t s = 0; s < S; ++s) {
        const float* ks = k + s * a.ldk;
        T acc = V::zero();
        for (int d = 0; d < full; d += W) acc = V::fmadd(V::load(qs + d), V::load(ks + d), acc);
        if (tail) acc = V::fmadd(V::load_partial(qs + full, tail), V::load_partial(ks + full, tail), acc);
        sc[s] = V::reduce_add(acc) + a.key_bias[s];
    }
    const float m = max_of<V>(sc, S);
    if (!(m > -INFINITY)) {   // every key masked (or S == 0): defined as a zero row
        for (int d = 0; d < hd; ++d) o[d] = 0.0f;
        return;
    }
    const float inv = 1.0f / exp_shifted_sum<V>(sc, m, sc, S);
    weighted_values_all<V>(1, sc, 1, S, a.v + int64_t(head) * hd, a.ldv, hd, &inv, o, a.ldo);
}

}  // namespace x86
}  // namespace exot
