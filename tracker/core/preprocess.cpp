#include "tracker/core/preprocess.h"

#include <cmath>
#include <stdexcept>

namespace exot {

void normalize_rgb(const uint8_t* rgb, size_t n_pixels, const Normalization& norm, float* out) {
    for (int c = 0; c < 3; ++c)
        if (!(norm.std[c] != 0.f) || !std::isfinite(norm.std[c]) || !std::isfinite(norm.mean[c]))
            throw std::invalid_argument("normalize_rgb: mean/std must be finite and std non-zero");
    // 256 values per channel, each computed with the same float32 operations as upstream.
    float lut[3][256];
    for (int c = 0; c < 3; ++c)
        for (int v = 0; v < 256; ++v)
            lut[c][v] = ((static_cast<float>(v) / 255.0f) - norm.mean[c]) / norm.std[c];
    for (size_t i = 0; i < n_pixels; ++i) {
        out[3 * i + 0] = lut[0][rgb[3 * i + 0]];
        out[3 * i + 1] = lut[1][rgb[3 * i + 1]];
        out[3 * i + 2] = lut[2][rgb[3 * i + 2]];
    }
}

std::vector<float> normalize_rgb(const uint8_t* rgb, size_t n_pixels, const Normalization& norm) {
    std::vector<float> out(n_pixels * 3);
    normalize_rgb(rgb, n_pixels, norm, out.data());
    return out;
}

}  // namespace exot
