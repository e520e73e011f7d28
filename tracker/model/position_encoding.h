// Feature-level padding mask and the transformer's sine position encoding (STARK/DETR
// PositionEmbeddingSine, normalize=True, scale 2*pi, N_steps = hidden_dim / 2 features per
// axis: 128 for the upstream hidden_dim 256), in float32 as upstream computes it.
//
// Upstream quirk kept on purpose: its frequency term uses integer division,
// dim_t = 10000 ** ((2 * (i // 2)) // N_steps) == 1 for every channel, so all even channels of
// an axis hold sin(embed) and all odd channels cos(embed) of the same angle.
#pragma once

#include <cstdint>
#include <vector>

namespace exot {

// The upstream EXOT-ST50 sizes (hidden_dim 256); the functions take any even channel count.
constexpr int kPosFeaturesPerAxis = 128;
constexpr int kPosChannels = 2 * kPosFeaturesPerAxis;

// Nearest downsampling of a [h, w] mask (1 = padding) to [out_h, out_w] as
// F.interpolate(mode="nearest"): source index floor(i * (float)h / out_h), clamped; for the
// backbone's stride 16 this is mask[16*i, 16*j]. Output row-major, one byte per cell.
std::vector<uint8_t> feature_mask(const uint8_t* mask, int h, int w, int out_h, int out_w);

// Sine encoding of an [hf, wf] feature mask, token-major: out[(i*wf + j) * C + c] with
// C = `channels` (the model's hidden_dim, even); channels 0..C/2-1 from the row (y)
// embedding, C/2..C-1 from the column (x) embedding, sin for even c and cos for odd c (c
// counted within the axis). A fully padded column/row gives (0, 1). Throws
// std::invalid_argument for an odd or non-positive channel count.
void sine_position_encoding(const uint8_t* feat_mask, int hf, int wf, float* out, int channels = kPosChannels);
std::vector<float> sine_position_encoding(const uint8_t* feat_mask, int hf, int wf, int channels = kPosChannels);

}  // namespace exot
