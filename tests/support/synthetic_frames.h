// Frames of generated tracking sequences for the end-to-end tests: a textured square (the
// target) moving over a noisy colour gradient, deterministic from a seed.
#pragma once

#include <cstdint>
#include <vector>

namespace exot_test {

// Fills px (RGB, w x h) with the background: red grows with x / x_div, green with y / y_div,
// plus noise from the linear congruential generator *rng (advanced once per pixel).
void draw_noisy_gradient(std::vector<uint8_t>& px, int w, int h, int x_div, int y_div, uint32_t* rng);

// Draws the target: a side x side checkerboard of `cell`-pixel squares in two warm colours,
// top-left at (x0, y0).
void draw_checker_square(std::vector<uint8_t>& px, int w, int x0, int y0, int side, int cell);

}  // namespace exot_test
