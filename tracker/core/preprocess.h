// Network input normalisation of a crop, exactly as the upstream tensor code computes it
// in float32: ((float(v) / 255) - mean[c]) / std[c], RGB channel order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace exot {

// Per-channel (R, G, B) statistics from the model config.
struct Normalization {
    float mean[3] = {0.f, 0.f, 0.f};
    float std[3] = {1.f, 1.f, 1.f};
};

// rgb: [n_pixels, 3] interleaved uint8; out: [n_pixels, 3] float (NHWC with N = 1).
// Throws std::invalid_argument if a std entry is zero or not finite.
void normalize_rgb(const uint8_t* rgb, size_t n_pixels, const Normalization& norm, float* out);
std::vector<float> normalize_rgb(const uint8_t* rgb, size_t n_pixels, const Normalization& norm);

}  // namespace exot
