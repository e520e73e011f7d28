// Feature-level padding mask and the transformer's sine position encoding (STARK/DETR
// PositionEmbeddingSine, normalize=True, scale 2*pi, 128 features per axis), in float32 as
// upstream computes it.
//
// Upstream quirk kept on purpose: its frequency term uses integer division,
// dim_t = 10000 ** ((2 * (i // 2)) // 128) == 1 for every channel, so all even channels of
// an axis hold sin(embed) and all odd channels cos(embed) of the same angle.
#pragma once

#include <cstdint>
#include <vector>

namespace exot {

constexpr int kPosFeaturesPerAxis = 128;
constexpr int kPosChannels = 2 * kPosFeaturesPerAxis;

// Nearest downsampling of a [h, w] mask (1 = padding) to [out_h, out_w] as
// F.interpolate(mode="nearest"): source index floor(i * (float)h / out_h), clamped; for the
// backbone's stride 16 this is mask[16*i, 16*j]. Output row-major, one byte per cell.
std::vector<uint8_t> feature_mask(const uint8_t* mask, int h, int w, int out_h, int out_w);

// Sine encoding of an [hf, wf] feature mask, token-major: out[(i*wf + j) * 256 + c];
// channels 0..127 from the row (y) embedding, 128..255 from the column (x) embedding,
// sin for even c and cos for odd c. A fully padded column/row gives (0, 1).
void sine_position_encoding(const uint8_t* feat_mask, int hf, int wf, float* out);
std::vector<float> sine_position_encoding(const uint8_t* feat_mask, int hf, int wf);

}  // namespace exot
