#include "tests/support/synthetic_frames.h"

#include <cstddef>

namespace exot_test {

void draw_noisy_gradient(std::vector<uint8_t>& px, int w, int h, int x_div, int y_div, uint32_t* rng) {
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            *rng = *rng * 1664525u + 1013904223u;
            uint8_t* p = &px[(size_t(y) * w + x) * 3];
            p[0] = uint8_t(40 + x / x_div + (*rng >> 28));
            p[1] = uint8_t(60 + y / y_div + ((*rng >> 24) & 15));
            p[2] = uint8_t(90 + ((*rng >> 20) & 15));
        }
}

void draw_checker_square(std::vector<uint8_t>& px, int w, int x0, int y0, int side, int cell) {
    for (int y = 0; y < side; ++y)
        for (int x = 0; x < side; ++x) {
            uint8_t* p = &px[(size_t(y0 + y) * w + x0 + x) * 3];
            const bool check = ((x / cell) + (y / cell)) % 2;
            p[0] = check ? 250 : 200;
            p[1] = check ? 140 : 30;
            p[2] = check ? 20 : 60;
        }
}

}  // namespace exot_test
