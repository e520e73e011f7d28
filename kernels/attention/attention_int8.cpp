#include "kernels/attention/attention_int8.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/scratch.h"
#include "engine/thread_pool.h"
#include "kernels/attention/attention.h"
#include "kernels/gemm/gemm_int8.h"
#include "kernels/attention/x86/attention_codes.h"

namespace exot {
namespace {

// Below this many query rows the fp32 kernel runs (see the header).
constexpr int64_t kMinInt8Rows = 8;
// Query rows per task (4 tiles of the AVX-512 kernel; measured against 32, 48, 64 and 128): its
// scores (kTileRows x S fp32, 118 KB at S = 528) stay in L2 between the two products.
constexpr int64_t kTileRows = 56;

// The per-head coded K and V of one call, kept between calls so that their storage is reused.
struct CodedHeads {
    std::vector<PackedInt8> keys, values;
    void resize(int heads) {
        while (static_cast<int>(keys.size()) < heads) {
            keys.emplace_back(0, 0, Isa::Scalar);
            values.emplace_back(0, 0, Isa::Scalar);
        }
    }
};

// Additive key bias of a padding mask (-inf where masked); false when every key is masked.
bool mask_bias(int64_t S, const uint8_t* mask, std::vector<float>& bias) {
    bias.assign(static_cast<size_t>(S), 0.0f);
    if (!mask) return S > 0;
    bool any = false;
    for (int64_t s = 0; s < S; ++s) {
        if (mask[s]) bias[static_cast<size_t>(s)] = -INFINITY;
        else any = true;
    }
    return any;
}

// The portable form of softmax_codes (x86/attention_codes.h), with the same polynomial exp.
float exp_nonpositive(float d) {
    if (std::isnan(d)) return d;
    d = std::max(-87.0f, d);
    const float n = std::nearbyint(d * 1.44269504f);
    const float r = std::fma(-n, 0.693147181f, d);
    float p = std::fma(1.0f / 24, r, 1.0f / 6);
    p = std::fma(p, r, 0.5f);
    p = std::fma(p, r, 1.0f);
    p = std::fma(p, r, 1.0f);
    return std::ldexp(p, static_cast<int>(n));
}

void softmax_codes_portable(int64_t rows, int64_t n, const float* x, int64_t ldx, uint8_t* codes, int64_t ldc,
                            float* sums) {
    for (int64_t r = 0; r < rows; ++r) {
        const float* xr = x + r * ldx;
        float m = -INFINITY;
        for (int64_t i = 0; i < n; ++i) m = std::max(m, xr[i]);
        float sum = 0.0f;
        for (int64_t i = 0; i < n; ++i) {
            const float e = exp_nonpositive(xr[i] - m);
            sum += e;
            codes[r * ldc + i] = std::isnan(e) ? 0 : static_cast<uint8_t>(std::nearbyint(e * 255.0f));
        }
        sums[r] = sum;
    }
}

void softmax_codes(int64_t rows, int64_t n, const float* x, int64_t ldx, uint8_t* codes, int64_t ldc, float* sums) {
    switch (active_isa()) {
        case Isa::Avx512: return x86::softmax_codes_avx512(rows, n, x, ldx, codes, ldc, sums);
        case Isa::Avx2: return x86::softmax_codes_avx2(rows, n, x, ldx, codes, ldc, sums);
        default: return softmax_codes_portable(rows, n, x, ldx, codes, ldc, sums);
    }
}

void zero_rows(int64_t L, int64_t width, float* out, int64_t ldo) {
    for (int64_t i = 0; i < L; ++i) std::fill(out + i * ldo, out + i * ldo + width, 0.0f);
}

}  // namespace

void attention_int8(int64_t L, int64_t S, int heads, int head_dim, const float* q, int64_t ldq, const float* k,
                    int64_t ldk, const float* v, int64_t ldv, const uint8_t* key_padding_mask, float scale, float* out,
                    int64_t ldo) {
    attention_check_args(L, S, heads, head_dim, q, ldq, k, ldk, v, ldv, out, ldo, "attention_int8");
    if (L < kMinInt8Rows) return attention(L, S, heads, head_dim, q, ldq, k, ldk, v, ldv, key_padding_mask, scale, out, ldo);
    thread_local std::vector<float> bias;
    if (!mask_bias(S, key_padding_mask, bias)) return zero_rows(L, int64_t(heads) * head_dim, out, ldo);

    // A lambda names a thread_local without capturing it (each worker would see its own): the
    // workers get this thread's through a reference.
    thread_local CodedHeads this_threads_heads;
    CodedHeads& coded = this_threads_heads;
    coded.resize(heads);
    ThreadPool& pool = current_pool();
    const int64_t hd = head_dim;
    // K_h as the B of scores = Q_h . K_h^T (B[d][s] = k[s][d]), the softmax scale folded into its
    // per-key scales; V_h as the B of out_h = P . V_h.
    pool.parallel_for(2 * int64_t(heads), [&](int64_t t, int) {
        const int64_t h = t % heads;
        if (t < heads) {
            PackedInt8& kp = coded.keys[static_cast<size_t>(h)];
            pack_int8_strided(k + h * hd, hd, S, 1, ldk, kp);
            for (float& s : kp.scale) s *= scale;
        } else {
            pack_int8_strided(v + h * hd, S, hd, ldv, 1, coded.values[static_cast<size_t>(h)]);
        }
    });

    GemmEpilogue score_ep;
    if (key_padding_mask) score_ep.bias = bias.data();
    const int64_t tiles = (L + kTileRows - 1) / kTileRows;
    const int64_t code_words = int8_coded_row_words(S), padded_S = (S + 3) / 4 * 4;
    pool.parallel_for(int64_t(heads) * tiles, [&](int64_t t, int) {
        const int64_t h = t / tiles, row0 = (t % tiles) * kTileRows;
        const int64_t rows = std::min(kTileRows, L - row0);
        thread_local ScratchBuffer scores_buf, codes_buf, scales_buf, zeros_buf, sums_buf;
        float* scores = scores_buf.get<float>(static_cast<size_t>(kTileRows * S));
        uint8_t* codes = codes_buf.get<uint8_t>(static_cast<size_t>(kTileRows * code_words * 4));
        float* row_scales = scales_buf.get<float>(static_cast<size_t>(kTileRows));
        int32_t* row_zeros = zeros_buf.get<int32_t>(static_cast<size_t>(kTileRows));
        float* sums = sums_buf.get<float>(static_cast<size_t>(kTileRows));
        // The task reads its block of q before it writes the same block of out (out may be q).
        gemm_int8_packed(rows, q + row0 * ldq + h * hd, ldq, coded.keys[static_cast<size_t>(h)], scores, S, score_ep,
                         false);
        // The weights' numerators e = exp(score - max) lie in (0, 1] with 1 the row's largest:
        // code = round(255 e) with zero point 0, and 1 / sum folded into the row's scale.
        softmax_codes(rows, S, scores, S, codes, code_words * 4, sums);
        for (int64_t r = 0; r < rows; ++r) {
            uint8_t* row = codes + r * code_words * 4;
            std::fill(row + S, row + padded_S, uint8_t{0});
            row_scales[r] = 1.0f / (255.0f * sums[r]);
            row_zeros[r] = 0;
        }
        gemm_int8_packed_coded(rows, codes, code_words, row_scales, row_zeros, coded.values[static_cast<size_t>(h)],
                               out + row0 * ldo + h * hd, ldo, GemmEpilogue{}, false);
    });
}

void attention_int8_reference(int64_t L, int64_t S, int heads, int head_dim, const float* q, int64_t ldq,
                              const float* k, int64_t ldk, const float* v, int64_t ldv,
                              const uint8_t* key_padding_mask, float scale, float* out, int64_t ldo) {
    attention_check_args(L, S, heads, head_dim, q, ldq, k, ldk, v, ldv, out, ldo, "attention_int8_reference");
    std::vector<float> bias;
    if (L == 0) return;
    if (!mask_bias(S, key_padding_mask, bias)) return zero_rows(L, int64_t(heads) * head_dim, out, ldo);
    const int64_t hd = head_dim;
    const int64_t qpad = (hd + 3) / 4 * 4;
    std::vector<uint8_t> qc(static_cast<size_t>(qpad)), pc(static_cast<size_t>(S));
    std::vector<double> score(static_cast<size_t>(S));
    for (int h = 0; h < heads; ++h) {
        PackedInt8 kp(0, 0, Isa::Scalar), vp(0, 0, Isa::Scalar);
        pack_int8_strided(k + h * hd, hd, S, 1, ldk, kp);
        pack_int8_strided(v + h * hd, S, hd, ldv, 1, vp);
        for (int64_t i = 0; i < L; ++i) {
            float sq = 0.f;
            int32_t zq = 0;
            int8_quantize_rows(q + i * ldq + h * hd, ldq, 1, hd, qc.data(), qpad, &sq, &zq);
            double m = -INFINITY;
            for (int64_t s = 0; s < S; ++s) {
                int64_t acc = 0;
                for (int64_t d = 0; d < hd; ++d) acc += int64_t(qc[size_t(d)]) * kp.q(d, s);
                acc -= int64_t(zq) * kp.sum[size_t(s)];
                score[size_t(s)] = double(sq) * double(kp.scale[size_t(s)]) * double(scale) * double(acc) +
                                   double(bias[size_t(s)]);
                m = std::max(m, score[size_t(s)]);
            }
            double sum = 0.0;
            for (int64_t s = 0; s < S; ++s) {
                const float e = float(std::exp(score[size_t(s)] - m));
                sum += e;
                pc[size_t(s)] = uint8_t(std::min(255.0f, std::max(0.0f, std::nearbyint(e * 255.0f))));
            }
            const double sp = 1.0 / (255.0 * sum);   // zero point 0: no correction term
            for (int64_t d = 0; d < hd; ++d) {
                int64_t acc = 0;
                for (int64_t s = 0; s < S; ++s) acc += int64_t(pc[size_t(s)]) * vp.q(s, d);
                out[i * ldo + h * hd + d] = float(sp * double(vp.scale[size_t(d)]) * double(acc));
            }
        }
    }
}

}  // namespace exot
