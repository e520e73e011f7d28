#include "tracker/viz/raster.h"

#include <algorithm>
#include <cmath>

namespace exot {

namespace {

void put(Image& im, int x, int y, Rgb c) {
    if (x < 0 || y < 0 || x >= im.width || y >= im.height) return;
    uint8_t* p = im.rgb.data() + (size_t(y) * im.width + x) * 3;
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
}

int floor_int(double v) {
    // Far-off coordinates (a box that left the frame) must not overflow the int conversion.
    return static_cast<int>(std::floor(std::clamp(v, -1e8, 1e8)));
}

}  // namespace

void fill_rect(Image& im, int x0, int y0, int x1, int y1, Rgb c) {
    x0 = std::max(x0, 0);
    y0 = std::max(y0, 0);
    x1 = std::min(x1, im.width);
    y1 = std::min(y1, im.height);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) put(im, x, y, c);
}

void shade_rect(Image& im, int x0, int y0, int x1, int y1, Rgb c, double alpha) {
    x0 = std::max(x0, 0);
    y0 = std::max(y0, 0);
    x1 = std::min(x1, im.width);
    y1 = std::min(y1, im.height);
    const double a = std::clamp(alpha, 0.0, 1.0);
    const uint8_t col[3] = {c.r, c.g, c.b};
    for (int y = y0; y < y1; ++y) {
        uint8_t* p = im.rgb.data() + (size_t(y) * im.width + x0) * 3;
        for (int x = x0; x < x1; ++x, p += 3)
            for (int k = 0; k < 3; ++k) p[k] = static_cast<uint8_t>(std::lround(p[k] * (1 - a) + col[k] * a));
    }
}

void draw_box(Image& im, const Box& b, Rgb c, int thickness) {
    if (!std::isfinite(b.x) || !std::isfinite(b.y) || !std::isfinite(b.w) || !std::isfinite(b.h)) return;
    const int t = std::max(1, thickness);
    const int x0 = floor_int(b.x), y0 = floor_int(b.y);
    const int x1 = std::max(x0 + 1, floor_int(b.x + b.w)), y1 = std::max(y0 + 1, floor_int(b.y + b.h));
    fill_rect(im, x0, y0, x1, std::min(y1, y0 + t), c);
    fill_rect(im, x0, std::max(y0, y1 - t), x1, y1, c);
    fill_rect(im, x0, y0, std::min(x1, x0 + t), y1, c);
    fill_rect(im, std::max(x0, x1 - t), y0, x1, y1, c);
}

void draw_dashed_box(Image& im, const Box& b, Rgb c, int thickness, int dash) {
    if (!std::isfinite(b.x) || !std::isfinite(b.y) || !std::isfinite(b.w) || !std::isfinite(b.h)) return;
    const int t = std::max(1, thickness), d = std::max(1, dash);
    const int x0 = floor_int(b.x), y0 = floor_int(b.y);
    const int x1 = std::max(x0 + 1, floor_int(b.x + b.w)), y1 = std::max(y0 + 1, floor_int(b.y + b.h));
    // Dashes of d pixels with gaps of d, starting at each corner.
    for (int x = x0; x < x1; x += 2 * d) {
        fill_rect(im, x, y0, std::min(x + d, x1), std::min(y1, y0 + t), c);
        fill_rect(im, x, std::max(y0, y1 - t), std::min(x + d, x1), y1, c);
    }
    for (int y = y0; y < y1; y += 2 * d) {
        fill_rect(im, x0, y, std::min(x1, x0 + t), std::min(y + d, y1), c);
        fill_rect(im, std::max(x0, x1 - t), y, x1, std::min(y + d, y1), c);
    }
}

void draw_line(Image& im, double x0, double y0, double x1, double y1, Rgb c, int thickness) {
    if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1)) return;
    const int t = std::max(1, thickness);
    const int lo = -(t - 1) / 2, hi = t / 2;
    // One square brush stamp per step along the longer axis.
    const double len = std::max(std::fabs(x1 - x0), std::fabs(y1 - y0));
    const int steps = static_cast<int>(std::min(std::ceil(len), 1e6)) + 1;
    for (int i = 0; i < steps; ++i) {
        const double s = steps > 1 ? double(i) / (steps - 1) : 0.0;
        const int x = static_cast<int>(std::lround(x0 + (x1 - x0) * s));
        const int y = static_cast<int>(std::lround(y0 + (y1 - y0) * s));
        for (int dy = lo; dy <= hi; ++dy)
            for (int dx = lo; dx <= hi; ++dx) put(im, x + dx, y + dy, c);
    }
}

}  // namespace exot
