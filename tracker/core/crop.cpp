#include "tracker/core/crop.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "tracker/core/resize_bilinear.h"

namespace exot {

namespace {

constexpr long long kMaxCropSize = 1 << 17;
// Keeps every corner computation far inside int range.
constexpr double kMaxCoordinate = 1 << 28;

// %g, not std::to_string's fixed 6 decimals, which shows a 1e-300 wide box as 0.000000.
std::string box_str(const Box& b) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "(%.6g, %.6g, %.6g, %.6g)", b.x, b.y, b.w, b.h);
    return buf;
}

// Frame-pixel span [lo, hi) of the window that upstream copies from the frame, in window
// coordinates. Upstream slices im[x1 + x1_pad : x2 - x2_pad] with x2_pad = max(x2 - W + 1, 0),
// i.e. the frame span [max(x1, 0), min(x2, W - 1)).
struct Span {
    int lo = 0, hi = 0;
    bool empty() const { return hi <= lo; }
};

Span valid_span(int x1, int crop, int frame) {
    const int x2 = x1 + crop;
    Span s;
    s.lo = std::max(x1, 0) - x1;
    s.hi = std::min(x2, frame - 1) - x1;
    return s;
}

}  // namespace

void sample_target(const Image& image, const Box& box, double factor, int out_size, Crop& out) {
    if (image.empty() || image.rgb.size() < static_cast<size_t>(image.width) * image.height * 3)
        throw std::invalid_argument("sample_target: empty image");
    if (!std::isfinite(box.x) || !std::isfinite(box.y) || !std::isfinite(box.w) || !std::isfinite(box.h))
        throw std::invalid_argument("sample_target: box " + box_str(box) + " is not finite");
    if (!(box.w > 0) || !(box.h > 0))
        throw std::invalid_argument("sample_target: box " + box_str(box) + " must have positive width and height");
    if (!(factor > 0) || !std::isfinite(factor))
        throw std::invalid_argument("sample_target: factor must be positive, got " + std::to_string(factor));
    if (out_size <= 0)
        throw std::invalid_argument("sample_target: output size must be positive, got " + std::to_string(out_size));

    const double crop_d = std::ceil(std::sqrt(box.w * box.h) * factor);
    if (!(crop_d >= 1))
        throw std::invalid_argument("sample_target: box " + box_str(box) + " is too small (crop size < 1)");
    if (crop_d > kMaxCropSize) {
        char side[32];
        std::snprintf(side, sizeof side, "%.6g", crop_d);  // may be inf when w * h overflows
        throw std::invalid_argument("sample_target: box " + box_str(box) + " gives a crop of " + side +
                                    " px, larger than " + std::to_string(kMaxCropSize));
    }
    const int crop = static_cast<int>(crop_d);
    const double x1_d = python_round(box.x + 0.5 * box.w - crop * 0.5);
    const double y1_d = python_round(box.y + 0.5 * box.h - crop * 0.5);
    if (std::abs(x1_d) > kMaxCoordinate || std::abs(y1_d) > kMaxCoordinate)
        throw std::invalid_argument("sample_target: box " + box_str(box) + " lies too far outside the frame");
    const int x1 = static_cast<int>(x1_d), y1 = static_cast<int>(y1_d);
    const int W = image.width, H = image.height;

    CropGeometry& g = out.geometry;
    g.crop_size = crop;
    g.x1 = x1;
    g.y1 = y1;
    g.pad_left = std::max(0, -x1);
    g.pad_right = std::max(x1 + crop - W + 1, 0);
    g.pad_top = std::max(0, -y1);
    g.pad_bottom = std::max(y1 + crop - H + 1, 0);

    const Span xs = valid_span(x1, crop, W), ys = valid_span(y1, crop, H);
    const bool any_pixel = !xs.empty() && !ys.empty();
    const bool full_rows = xs.lo == 0 && xs.hi == crop;

    out.size = out_size;
    out.resize_factor = static_cast<double>(out_size) / crop;
    const size_t n_out = static_cast<size_t>(out_size) * static_cast<size_t>(out_size);
    out.rgb.resize(n_out * 3);
    out.mask.resize(n_out);

    // Rows of the zero-padded window, built on demand (only the rows the resize reads).
    const std::vector<uint8_t> black(static_cast<size_t>(crop) * 3, 0);
    RowFetch<uint8_t> window_row = [&](int r, uint8_t* scratch) -> const uint8_t* {
        if (!any_pixel || r < ys.lo || r >= ys.hi) return black.data();
        const uint8_t* frame_row = image.row(y1 + r) + static_cast<size_t>(x1 + xs.lo) * 3;
        if (full_rows) return frame_row;
        std::memset(scratch, 0, static_cast<size_t>(xs.lo) * 3);
        std::memcpy(scratch + static_cast<size_t>(xs.lo) * 3, frame_row, static_cast<size_t>(xs.hi - xs.lo) * 3);
        std::memset(scratch + static_cast<size_t>(xs.hi) * 3, 0, static_cast<size_t>(crop - xs.hi) * 3);
        return scratch;
    };
    resize_bilinear_u8(window_row, crop, crop, 3, out.rgb.data(), out_size, out_size);

    // Upstream's mask: float64 ones with zeros over the copied frame pixels, resized the
    // same way, then "!= 0" (so any tap touching padding marks the output as padding).
    std::vector<double> ones(static_cast<size_t>(crop), 1.0);
    std::vector<double> inner(static_cast<size_t>(crop), 1.0);
    if (any_pixel) std::fill(inner.begin() + xs.lo, inner.begin() + xs.hi, 0.0);
    RowFetch<double> mask_row = [&](int r, double*) -> const double* {
        return (any_pixel && r >= ys.lo && r < ys.hi) ? inner.data() : ones.data();
    };
    std::vector<double> mask_f(n_out);
    resize_bilinear_f64(mask_row, crop, crop, 1, mask_f.data(), out_size, out_size);
    for (size_t i = 0; i < n_out; ++i) out.mask[i] = mask_f[i] != 0.0 ? 1 : 0;
}

Crop sample_target(const Image& image, const Box& box, double factor, int out_size) {
    Crop c;
    sample_target(image, box, factor, out_size, c);
    return c;
}

}  // namespace exot
