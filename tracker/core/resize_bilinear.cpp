#include "tracker/core/resize_bilinear.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace exot {

namespace {

// OpenCV's INTER_RESIZE_COEF_BITS: 8-bit resize weights are integers out of 2048.
constexpr int kCoefBits = 11;
constexpr int kCoefOne = 1 << kCoefBits;

// cvRound: nearest, ties to even (the default floating-point rounding mode).
int round_half_even(double v) { return static_cast<int>(std::nearbyint(v)); }

int16_t fixed_coef(float c) {
    const int v = round_half_even(c * static_cast<float>(kCoefOne));
    return static_cast<int16_t>(std::min(32767, std::max(-32768, v)));
}

void check_args(const char* fn, int src_w, int src_h, int channels, int dst_w, int dst_h) {
    if (src_w <= 0 || src_h <= 0 || dst_w <= 0 || dst_h <= 0)
        throw std::invalid_argument(std::string(fn) + ": sizes must be positive (source " +
                                    std::to_string(src_w) + "x" + std::to_string(src_h) + ", output " +
                                    std::to_string(dst_w) + "x" + std::to_string(dst_h) + ")");
    if (channels < 1 || channels > 4)
        throw std::invalid_argument(std::string(fn) + ": channels must be 1..4, got " +
                                    std::to_string(channels));
}

// Horizontal taps per output column, as OpenCV computes them: the source position is
// (dx + 0.5) * scale - 0.5 rounded to float; outside the image the nearest edge pixel is
// used alone. Columns from `two_tap_end` on read only pixel `sx` (the right edge).
struct ColumnTaps {
    std::vector<int> sx;
    std::vector<float> fx;  // weight of pixel sx + 1
    int two_tap_end = 0;
};

ColumnTaps column_taps(int src_w, int dst_w) {
    const double scale = 1.0 / (static_cast<double>(dst_w) / src_w);
    ColumnTaps t;
    t.sx.resize(static_cast<size_t>(dst_w));
    t.fx.resize(static_cast<size_t>(dst_w));
    t.two_tap_end = dst_w;
    for (int dx = 0; dx < dst_w; ++dx) {
        float fx = static_cast<float>((dx + 0.5) * scale - 0.5);
        int sx = static_cast<int>(std::floor(fx));
        fx -= static_cast<float>(sx);
        if (sx < 0) {
            fx = 0.f;
            sx = 0;
        }
        if (sx + 1 >= src_w) {
            t.two_tap_end = std::min(t.two_tap_end, dx);
            if (sx >= src_w - 1) {
                fx = 0.f;
                sx = src_w - 1;
            }
        }
        t.sx[static_cast<size_t>(dx)] = sx;
        t.fx[static_cast<size_t>(dx)] = fx;
    }
    return t;
}

// Vertical taps: unlike columns, the fraction is kept at the borders and the two source
// rows are clamped into the image (so an edge row may be blended with itself).
struct RowTaps {
    std::vector<int> row0, row1;
    std::vector<float> fy;  // weight of row1
};

int clamp_row(int y, int h) { return y < 0 ? 0 : (y < h ? y : h - 1); }

RowTaps row_taps(int src_h, int dst_h) {
    const double scale = 1.0 / (static_cast<double>(dst_h) / src_h);
    RowTaps t;
    t.row0.resize(static_cast<size_t>(dst_h));
    t.row1.resize(static_cast<size_t>(dst_h));
    t.fy.resize(static_cast<size_t>(dst_h));
    for (int dy = 0; dy < dst_h; ++dy) {
        float fy = static_cast<float>((dy + 0.5) * scale - 0.5);
        const int sy = static_cast<int>(std::floor(fy));
        fy -= static_cast<float>(sy);
        t.row0[static_cast<size_t>(dy)] = clamp_row(sy, src_h);
        t.row1[static_cast<size_t>(dy)] = clamp_row(sy + 1, src_h);
        t.fy[static_cast<size_t>(dy)] = fy;
    }
    return t;
}

// cv::resize turns INTER_LINEAR into its 2x2 "area fast" average when both scale
// factors are exactly 2 (tested the way OpenCV tests it).
bool is_exact_halving(int src_w, int src_h, int dst_w, int dst_h) {
    const double scale_x = 1.0 / (static_cast<double>(dst_w) / src_w);
    const double scale_y = 1.0 / (static_cast<double>(dst_h) / src_h);
    const int iscale_x = round_half_even(scale_x);
    const int iscale_y = round_half_even(scale_y);
    return std::abs(scale_x - iscale_x) < DBL_EPSILON && std::abs(scale_y - iscale_y) < DBL_EPSILON &&
           iscale_x == 2 && iscale_y == 2;
}

// Horizontally resized rows, two at a time (the vertical pass blends two of them).
template <typename W>
class RowPair {
public:
    explicit RowPair(size_t n) {
        buf_[0].resize(n);
        buf_[1].resize(n);
    }
    // Row y's buffer, computed with `fill(y, out)` unless cached; never evicts row `keep`.
    template <typename Fill>
    const W* get(int y, int keep, const Fill& fill) {
        for (int s = 0; s < 2; ++s)
            if (idx_[s] == y) return buf_[s].data();
        const int s = (idx_[0] == keep) ? 1 : 0;
        fill(y, buf_[s].data());
        idx_[s] = y;
        return buf_[s].data();
    }

private:
    std::vector<W> buf_[2];
    int idx_[2] = {-1, -1};
};

template <typename T>
void copy_rows(const RowFetch<T>& src, int w, int h, int cn, T* dst) {
    const size_t n = static_cast<size_t>(w) * static_cast<size_t>(cn);
    std::vector<T> scratch(n);
    for (int y = 0; y < h; ++y) {
        const T* s = src(y, scratch.data());
        std::memcpy(dst + static_cast<size_t>(y) * n, s, n * sizeof(T));
    }
}

// 2x2 average of OpenCV's area-fast path; 8-bit: (a+b+c+d+2)>>2 for 1, 3 and 4 channels,
// the generic rounding of sum*0.25f otherwise.
void halve_u8(const RowFetch<uint8_t>& src, int src_w, int cn, uint8_t* dst, int dst_w, int dst_h) {
    const size_t src_n = static_cast<size_t>(src_w) * static_cast<size_t>(cn);
    const size_t n = static_cast<size_t>(dst_w) * static_cast<size_t>(cn);
    std::vector<uint8_t> s0(src_n), s1(src_n);
    for (int dy = 0; dy < dst_h; ++dy) {
        const uint8_t* r0 = src(2 * dy, s0.data());
        const uint8_t* r1 = src(2 * dy + 1, s1.data());
        uint8_t* d = dst + static_cast<size_t>(dy) * n;
        for (size_t x = 0; x < n; ++x) {
            const size_t i = (x / static_cast<size_t>(cn)) * 2 * static_cast<size_t>(cn) + x % static_cast<size_t>(cn);
            const int sum = r0[i] + r0[i + static_cast<size_t>(cn)] + r1[i] + r1[i + static_cast<size_t>(cn)];
            if (cn == 2)
                d[x] = static_cast<uint8_t>(std::min(255, round_half_even(static_cast<float>(sum) * 0.25f)));
            else
                d[x] = static_cast<uint8_t>((sum + 2) >> 2);
        }
    }
}

void halve_f64(const RowFetch<double>& src, int src_w, int cn, double* dst, int dst_w, int dst_h) {
    const size_t src_n = static_cast<size_t>(src_w) * static_cast<size_t>(cn);
    const size_t n = static_cast<size_t>(dst_w) * static_cast<size_t>(cn);
    std::vector<double> s0(src_n), s1(src_n);
    for (int dy = 0; dy < dst_h; ++dy) {
        const double* r0 = src(2 * dy, s0.data());
        const double* r1 = src(2 * dy + 1, s1.data());
        double* d = dst + static_cast<size_t>(dy) * n;
        for (size_t x = 0; x < n; ++x) {
            const size_t i = (x / static_cast<size_t>(cn)) * 2 * static_cast<size_t>(cn) + x % static_cast<size_t>(cn);
            const double sum = 0.0 + (((r0[i] + r0[i + static_cast<size_t>(cn)]) + r1[i]) + r1[i + static_cast<size_t>(cn)]);
            d[x] = sum * static_cast<double>(0.25f);
        }
    }
}

}  // namespace

void resize_bilinear_u8(const RowFetch<uint8_t>& src, int src_w, int src_h, int cn,
                        uint8_t* dst, int dst_w, int dst_h) {
    check_args("resize_bilinear_u8", src_w, src_h, cn, dst_w, dst_h);
    if (src_w == dst_w && src_h == dst_h) return copy_rows(src, src_w, src_h, cn, dst);
    if (is_exact_halving(src_w, src_h, dst_w, dst_h)) return halve_u8(src, src_w, cn, dst, dst_w, dst_h);

    const ColumnTaps cols = column_taps(src_w, dst_w);
    const RowTaps rows = row_taps(src_h, dst_h);
    std::vector<int16_t> alpha(2 * static_cast<size_t>(dst_w));
    for (int dx = 0; dx < dst_w; ++dx) {
        const float fx = cols.fx[static_cast<size_t>(dx)];
        alpha[2 * static_cast<size_t>(dx)] = fixed_coef(1.f - fx);
        alpha[2 * static_cast<size_t>(dx) + 1] = fixed_coef(fx);
    }

    const size_t n = static_cast<size_t>(dst_w) * static_cast<size_t>(cn);
    std::vector<uint8_t> scratch(static_cast<size_t>(src_w) * static_cast<size_t>(cn));
    // Horizontal pass: exact integer sums S0*a0 + S1*a1 (scale 2048).
    auto hresize = [&](int y, int* out) {
        const uint8_t* s = src(y, scratch.data());
        int dx = 0;
        for (; dx < cols.two_tap_end; ++dx) {
            const uint8_t* p = s + static_cast<size_t>(cols.sx[static_cast<size_t>(dx)]) * cn;
            const int a0 = alpha[2 * static_cast<size_t>(dx)], a1 = alpha[2 * static_cast<size_t>(dx) + 1];
            for (int c = 0; c < cn; ++c) out[dx * cn + c] = p[c] * a0 + p[c + cn] * a1;
        }
        for (; dx < dst_w; ++dx) {
            const uint8_t* p = s + static_cast<size_t>(cols.sx[static_cast<size_t>(dx)]) * cn;
            for (int c = 0; c < cn; ++c) out[dx * cn + c] = p[c] * kCoefOne;
        }
    };

    RowPair<int> pair(n);
    for (int dy = 0; dy < dst_h; ++dy) {
        const int y0 = rows.row0[static_cast<size_t>(dy)], y1 = rows.row1[static_cast<size_t>(dy)];
        const int* r0 = pair.get(y0, y1, hresize);
        const int* r1 = pair.get(y1, y0, hresize);
        const float fy = rows.fy[static_cast<size_t>(dy)];
        const int b0 = fixed_coef(1.f - fy), b1 = fixed_coef(fy);
        uint8_t* d = dst + static_cast<size_t>(dy) * n;
        // OpenCV's vertical pass: shift each sum down by 4, keep the high 16 bits of the
        // product with the weight, then round away the last 2 bits (22 bits in total).
        for (size_t x = 0; x < n; ++x) {
            const int v = (((b0 * (r0[x] >> 4)) >> 16) + ((b1 * (r1[x] >> 4)) >> 16) + 2) >> 2;
            d[x] = static_cast<uint8_t>(std::min(255, std::max(0, v)));
        }
    }
}

void resize_bilinear_f64(const RowFetch<double>& src, int src_w, int src_h, int cn,
                         double* dst, int dst_w, int dst_h) {
    check_args("resize_bilinear_f64", src_w, src_h, cn, dst_w, dst_h);
    if (src_w == dst_w && src_h == dst_h) return copy_rows(src, src_w, src_h, cn, dst);
    if (is_exact_halving(src_w, src_h, dst_w, dst_h)) return halve_f64(src, src_w, cn, dst, dst_w, dst_h);

    const ColumnTaps cols = column_taps(src_w, dst_w);
    const RowTaps rows = row_taps(src_h, dst_h);
    const size_t n = static_cast<size_t>(dst_w) * static_cast<size_t>(cn);
    std::vector<double> scratch(static_cast<size_t>(src_w) * static_cast<size_t>(cn));
    // Float weights, double products (OpenCV's HResizeLinear<double, double, float>).
    auto hresize = [&](int y, double* out) {
        const double* s = src(y, scratch.data());
        int dx = 0;
        for (; dx < cols.two_tap_end; ++dx) {
            const double* p = s + static_cast<size_t>(cols.sx[static_cast<size_t>(dx)]) * cn;
            const float fx = cols.fx[static_cast<size_t>(dx)];
            const double a0 = static_cast<double>(1.f - fx), a1 = static_cast<double>(fx);
            for (int c = 0; c < cn; ++c) out[dx * cn + c] = p[c] * a0 + p[c + cn] * a1;
        }
        for (; dx < dst_w; ++dx) {
            const double* p = s + static_cast<size_t>(cols.sx[static_cast<size_t>(dx)]) * cn;
            for (int c = 0; c < cn; ++c) out[dx * cn + c] = p[c];
        }
    };

    RowPair<double> pair(n);
    for (int dy = 0; dy < dst_h; ++dy) {
        const int y0 = rows.row0[static_cast<size_t>(dy)], y1 = rows.row1[static_cast<size_t>(dy)];
        const double* r0 = pair.get(y0, y1, hresize);
        const double* r1 = pair.get(y1, y0, hresize);
        const float fy = rows.fy[static_cast<size_t>(dy)];
        const double b0 = static_cast<double>(1.f - fy), b1 = static_cast<double>(fy);
        double* d = dst + static_cast<size_t>(dy) * n;
        for (size_t x = 0; x < n; ++x) d[x] = r0[x] * b0 + r1[x] * b1;
    }
}

void resize_bilinear_u8(const uint8_t* src, int src_w, int src_h, size_t src_stride, int cn,
                        uint8_t* dst, int dst_w, int dst_h, size_t dst_stride) {
    if (!src || !dst) throw std::invalid_argument("resize_bilinear_u8: null buffer");
    check_args("resize_bilinear_u8", src_w, src_h, cn, dst_w, dst_h);
    const size_t n = static_cast<size_t>(dst_w) * static_cast<size_t>(cn);
    RowFetch<uint8_t> rows = [&](int y, uint8_t*) { return src + static_cast<size_t>(y) * src_stride; };
    if (dst_stride == n) return resize_bilinear_u8(rows, src_w, src_h, cn, dst, dst_w, dst_h);
    std::vector<uint8_t> tmp(n * static_cast<size_t>(dst_h));
    resize_bilinear_u8(rows, src_w, src_h, cn, tmp.data(), dst_w, dst_h);
    for (int y = 0; y < dst_h; ++y)
        std::memcpy(dst + static_cast<size_t>(y) * dst_stride, tmp.data() + static_cast<size_t>(y) * n, n);
}

void resize_bilinear_f64(const double* src, int src_w, int src_h, size_t src_stride, int cn,
                         double* dst, int dst_w, int dst_h, size_t dst_stride) {
    if (!src || !dst) throw std::invalid_argument("resize_bilinear_f64: null buffer");
    check_args("resize_bilinear_f64", src_w, src_h, cn, dst_w, dst_h);
    const size_t n = static_cast<size_t>(dst_w) * static_cast<size_t>(cn);
    RowFetch<double> rows = [&](int y, double*) { return src + static_cast<size_t>(y) * src_stride; };
    if (dst_stride == n) return resize_bilinear_f64(rows, src_w, src_h, cn, dst, dst_w, dst_h);
    std::vector<double> tmp(n * static_cast<size_t>(dst_h));
    resize_bilinear_f64(rows, src_w, src_h, cn, tmp.data(), dst_w, dst_h);
    for (int y = 0; y < dst_h; ++y)
        std::memcpy(dst + static_cast<size_t>(y) * dst_stride, tmp.data() + static_cast<size_t>(y) * n,
                    n * sizeof(double));
}

}  // namespace exot
