#include "tracker/model/position_encoding.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace exot {

std::vector<uint8_t> feature_mask(const uint8_t* mask, int h, int w, int out_h, int out_w) {
    if (!mask || h <= 0 || w <= 0 || out_h <= 0 || out_w <= 0)
        throw std::invalid_argument("feature_mask: empty mask or non-positive size");
    // PyTorch's nearest index: identity for equal sizes, else floor(i * (float)in / out).
    auto src_index = [](int i, int in, int out) {
        if (in == out) return i;
        const float scale = static_cast<float>(in) / static_cast<float>(out);
        const int s = static_cast<int>(std::floor(static_cast<float>(i) * scale));
        return std::min(s, in - 1);
    };
    std::vector<uint8_t> out(static_cast<size_t>(out_h) * static_cast<size_t>(out_w));
    for (int i = 0; i < out_h; ++i) {
        const int si = src_index(i, h, out_h);
        for (int j = 0; j < out_w; ++j)
            out[static_cast<size_t>(i) * out_w + j] =
                mask[static_cast<size_t>(si) * w + static_cast<size_t>(src_index(j, w, out_w))] != 0 ? 1 : 0;
    }
    return out;
}

void sine_position_encoding(const uint8_t* feat_mask, int hf, int wf, float* out, int channels) {
    if (!feat_mask || !out || hf <= 0 || wf <= 0)
        throw std::invalid_argument("sine_position_encoding: empty mask or non-positive size");
    // Upstream builds N_steps = hidden_dim // 2 features per axis and concatenates the two
    // axes, so an odd hidden_dim could not be added to the features at all.
    if (channels <= 0 || channels % 2 != 0)
        throw std::invalid_argument("sine_position_encoding: the channel count (hidden_dim) must be even and positive, got " +
                                    std::to_string(channels));
    const int per_axis = channels / 2;
    const float eps = 1e-6f;
    const double pi = 3.14159265358979323846;  // Python math.pi
    const float scale = static_cast<float>(2.0 * pi);
    const size_t n = static_cast<size_t>(hf) * static_cast<size_t>(wf);
    // Cumulative counts of unpadded cells down each column (y) and along each row (x);
    // small integers, so exact in float32 like torch's cumsum.
    std::vector<float> y_embed(n), x_embed(n);
    for (int j = 0; j < wf; ++j) {
        float acc = 0.f;
        for (int i = 0; i < hf; ++i) {
            acc += feat_mask[static_cast<size_t>(i) * wf + j] ? 0.f : 1.f;
            y_embed[static_cast<size_t>(i) * wf + j] = acc;
        }
    }
    for (int i = 0; i < hf; ++i) {
        float acc = 0.f;
        for (int j = 0; j < wf; ++j) {
            acc += feat_mask[static_cast<size_t>(i) * wf + j] ? 0.f : 1.f;
            x_embed[static_cast<size_t>(i) * wf + j] = acc;
        }
    }
    for (int i = 0; i < hf; ++i) {
        for (int j = 0; j < wf; ++j) {
            const size_t t = static_cast<size_t>(i) * wf + j;
            const float y_last = y_embed[static_cast<size_t>(hf - 1) * wf + j];
            const float x_last = x_embed[static_cast<size_t>(i) * wf + (wf - 1)];
            const float y = y_embed[t] / (y_last + eps) * scale;
            const float x = x_embed[t] / (x_last + eps) * scale;
            const float sy = std::sin(y), cy = std::cos(y), sx = std::sin(x), cx = std::cos(x);
            float* o = out + t * static_cast<size_t>(channels);
            for (int c = 0; c < per_axis; ++c) {
                o[c] = (c % 2) ? cy : sy;
                o[per_axis + c] = (c % 2) ? cx : sx;
            }
        }
    }
}

std::vector<float> sine_position_encoding(const uint8_t* feat_mask, int hf, int wf, int channels) {
    if (hf <= 0 || wf <= 0 || channels <= 0)
        throw std::invalid_argument("sine_position_encoding: empty mask or non-positive size");
    std::vector<float> out(static_cast<size_t>(hf) * static_cast<size_t>(wf) * static_cast<size_t>(channels));
    sine_position_encoding(feat_mask, hf, wf, out.data(), channels);
    return out;
}

}  // namespace exot
