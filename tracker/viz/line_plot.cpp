#include "tracker/viz/line_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "tracker/viz/bitmap_font.h"

namespace exot {
namespace {

const Rgb kBackground{255, 255, 255}, kAxis{40, 40, 40}, kGrid{225, 225, 225}, kText{20, 20, 20};

// A step of 1, 2 or 5 times a power of ten giving about 5 to 10 ticks over `span`.
double tick_step(double span) {
    const double p = std::pow(10.0, std::floor(std::log10(span)));
    for (double m : {0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0})
        if (span / (m * p) <= 10) return m * p;
    return 10 * p;
}

std::string tick_label(double v, double step) {
    char buf[32];
    const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v + 0.0);
    return buf;
}

}  // namespace

Image render_line_plot(const LinePlot& p, int width, int height) {
    if (width < 200 || height < 150) throw std::invalid_argument("render_line_plot: plot smaller than 200x150");
    if (!(p.x_max > p.x_min) || !(p.y_max > p.y_min) || !std::isfinite(p.x_max - p.x_min) ||
        !std::isfinite(p.y_max - p.y_min))
        throw std::invalid_argument("render_line_plot: empty or inverted axis range");
    for (const PlotSeries& s : p.series)
        if (s.x.size() != s.y.size())
            throw std::invalid_argument("render_line_plot: series '" + s.label + "' has x and y of different lengths");
    Image im;
    im.width = width;
    im.height = height;
    im.rgb.assign(size_t(width) * height * 3, 255);
    fill_rect(im, 0, 0, width, height, kBackground);

    const int left = 60, right = width - 16, top = p.title.empty() ? 16 : 34, bottom = height - 44;
    auto px = [&](double x) { return left + (x - p.x_min) / (p.x_max - p.x_min) * (right - left); };
    auto py = [&](double y) { return bottom - (y - p.y_min) / (p.y_max - p.y_min) * (bottom - top); };

    if (!p.title.empty()) draw_text(im, (width - text_width(p.title, 2)) / 2, 8, p.title, kText, 2);

    // Grid, ticks and their numbers.
    const double xs = tick_step(p.x_max - p.x_min), ys = tick_step(p.y_max - p.y_min);
    for (double v = std::ceil(p.x_min / xs - 1e-9) * xs; v <= p.x_max + 1e-9 * xs; v += xs) {
        const int x = static_cast<int>(std::lround(px(v)));
        fill_rect(im, x, top, x + 1, bottom, kGrid);
        fill_rect(im, x, bottom, x + 1, bottom + 4, kAxis);
        const std::string s = tick_label(v, xs);
        draw_text(im, x - text_width(s, 1) / 2, bottom + 8, s, kText, 1);
    }
    for (double v = std::ceil(p.y_min / ys - 1e-9) * ys; v <= p.y_max + 1e-9 * ys; v += ys) {
        const int y = static_cast<int>(std::lround(py(v)));
        fill_rect(im, left, y, right, y + 1, kGrid);
        fill_rect(im, left - 4, y, left, y + 1, kAxis);
        const std::string s = tick_label(v, ys);
        draw_text(im, left - 8 - text_width(s, 1), y - 3, s, kText, 1);
    }
    if (!p.x_label.empty())
        draw_text(im, (left + right - text_width(p.x_label, 1)) / 2, height - 16, p.x_label, kText, 1);
    if (!p.y_label.empty()) draw_text(im, 4, top - 12 < 0 ? 0 : top - 12, p.y_label, kText, 1);

    // The series, clipped to the plot area by clamping into it.
    auto cx = [&](double x) { return std::min<double>(std::max<double>(px(x), left), right); };
    auto cy = [&](double y) { return std::min<double>(std::max<double>(py(y), top), bottom); };
    for (const PlotSeries& s : p.series)
        for (size_t i = 1; i < s.x.size(); ++i)
            if (std::isfinite(s.x[i - 1]) && std::isfinite(s.y[i - 1]) && std::isfinite(s.x[i]) &&
                std::isfinite(s.y[i]))
                draw_line(im, cx(s.x[i - 1]), cy(s.y[i - 1]), cx(s.x[i]), cy(s.y[i]), s.color, 2);

    // Axes on top of the grid.
    fill_rect(im, left, top, left + 1, bottom + 1, kAxis);
    fill_rect(im, left, bottom, right, bottom + 1, kAxis);

    // Legend in the top-right corner of the plot area.
    int rows = 0, legend_w = 0;
    for (const PlotSeries& s : p.series)
        if (!s.label.empty()) ++rows, legend_w = std::max(legend_w, 26 + text_width(s.label, 1));
    if (rows) {
        const int lx = right - legend_w - 10, ly = top + 6;
        fill_rect(im, lx - 6, ly - 6, right - 4, ly + rows * 14 + 2, kBackground);
        int y = ly;
        for (const PlotSeries& s : p.series) {
            if (s.label.empty()) continue;
            fill_rect(im, lx, y + 2, lx + 18, y + 5, s.color);
            draw_text(im, lx + 24, y, s.label, kText, 1);
            y += 14;
        }
    }
    return im;
}

}  // namespace exot
