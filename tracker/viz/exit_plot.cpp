#include "tracker/viz/exit_plot.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "tracker/viz/bitmap_font.h"
#include "tracker/viz/raster.h"

namespace exot {

namespace {

const Rgb kBackground{255, 255, 255}, kAxis{40, 40, 40}, kGrid{225, 225, 225}, kText{20, 20, 20};
const Rgb kAvg{20, 70, 200}, kRaw{150, 180, 235}, kThreshold{120, 120, 120};
const Rgb kExit{215, 40, 40}, kStay{235, 235, 235}, kPresent{40, 160, 60}, kAbsent{90, 90, 90};

std::string fmt(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", v);
    return buf;
}

// A step of 1, 2 or 5 times a power of ten giving at most `max_ticks` ticks over `span`.
int tick_step(int span, int max_ticks) {
    for (int p = 1;; p *= 10)
        for (int m : {1, 2, 5})
            if (span / (m * p) < max_ticks) return m * p;
}

}  // namespace

Image render_exit_plot(const ExitPlotData& d, int width, int height) {
    const size_t n = d.frame.size();
    if (d.score_avg.size() != n || d.score_perturbed.size() != n || d.exit.size() != n ||
        (!d.present.empty() && d.present.size() != n))
        throw std::invalid_argument("render_exit_plot: series of different lengths");
    if (width < 200 || height < 150) throw std::invalid_argument("render_exit_plot: plot smaller than 200x150");

    Image im;
    im.width = width;
    im.height = height;
    im.rgb.assign(size_t(width) * height * 3, 255);
    fill_rect(im, 0, 0, width, height, kBackground);

    const bool gt = !d.present.empty();
    const int left = 64, right = width - 14, top = 30;
    const int band_h = 12, bands = gt ? 2 : 1;
    const int bottom = height - 30 - bands * (band_h + 4) - 8;

    // Legend.
    int lx = left;
    auto legend = [&](Rgb c, const std::string& label) {
        fill_rect(im, lx, 12, lx + 16, 15, c);
        draw_text(im, lx + 20, 10, label, kText, 1);
        lx += 20 + text_width(label, 1) + 16;
    };
    legend(kAvg, "SCORE AVG");
    legend(kRaw, "SCORE PERTURBED");
    if (std::isfinite(d.threshold)) legend(kThreshold, "THRESHOLD " + fmt(d.threshold));
    legend(kExit, "EXIT");
    if (gt) legend(kPresent, "TARGET IN VIEW (GROUND TRUTH)");

    // Value range over everything drawn, padded so lines do not touch the frame.
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < n; ++i)
        for (double v : {double(d.score_avg[i]), double(d.score_perturbed[i])})
            if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    if (std::isfinite(d.threshold)) lo = std::min(lo, d.threshold), hi = std::max(hi, d.threshold);
    if (!std::isfinite(lo)) lo = 0, hi = 1;
    if (hi - lo < 1e-6) lo -= 0.5, hi += 0.5;
    const double pad = 0.06 * (hi - lo);
    lo -= pad;
    hi += pad;

    const int f0 = n ? d.frame.front() : 0;
    const int span = n ? std::max(1, d.frame.back() - f0 + 1) : 1;
    auto px = [&](double f) { return left + (f - f0 + 0.5) / span * (right - left); };
    auto py = [&](double v) { return bottom - (v - lo) / (hi - lo) * (bottom - top); };

    // Grid and y labels.
    for (int k = 0; k <= 4; ++k) {
        const double v = lo + (hi - lo) * k / 4;
        const int y = static_cast<int>(py(v));
        fill_rect(im, left, y, right, y + 1, kGrid);
        const std::string s = fmt(v);
        draw_text(im, left - 6 - text_width(s, 1), y - 3, s, kText, 1);
    }
    if (std::isfinite(d.threshold)) {
        const int y = static_cast<int>(py(d.threshold));
        for (int x = left; x < right; x += 8) fill_rect(im, x, y, std::min(x + 5, right), y + 1, kThreshold);
    }

    // The two score lines; a non-finite value breaks the line.
    auto series = [&](const std::vector<float>& v, Rgb c, int thick) {
        for (size_t i = 1; i < n; ++i)
            if (std::isfinite(v[i - 1]) && std::isfinite(v[i]))
                draw_line(im, px(d.frame[i - 1]), py(v[i - 1]), px(d.frame[i]), py(v[i]), c, thick);
        if (n == 1 && std::isfinite(v[0])) draw_line(im, px(d.frame[0]) - 2, py(v[0]), px(d.frame[0]) + 2, py(v[0]), c, thick);
    };
    series(d.score_perturbed, kRaw, 1);
    series(d.score_avg, kAvg, 2);

    // Axes.
    fill_rect(im, left, top, left + 1, bottom + 1, kAxis);
    fill_rect(im, left, bottom, right, bottom + 1, kAxis);

    // Bands: one cell per frame.
    auto band = [&](int y, const std::string& label, auto colour_of) {
        draw_text(im, left - 6 - text_width(label, 1), y + 3, label, kText, 1);
        for (size_t i = 0; i < n; ++i) {
            const int xa = static_cast<int>(px(d.frame[i] - 0.5)), xb = static_cast<int>(px(d.frame[i] + 0.5));
            fill_rect(im, xa, y, std::max(xa + 1, xb), y + band_h, colour_of(i));
        }
    };
    int by = bottom + 8;
    band(by, "EXIT", [&](size_t i) { return d.exit[i] ? kExit : kStay; });
    if (gt) {
        by += band_h + 4;
        band(by, "GT", [&](size_t i) { return d.present[i] > 0 ? kPresent : d.present[i] == 0 ? kAbsent : kStay; });
    }

    // Frame numbers under the bands.
    const int ty = by + band_h + 6;
    if (n) {
        const int step = tick_step(span, 10);
        for (int f = (f0 + step - 1) / step * step; f < f0 + span; f += step) {
            const int x = static_cast<int>(px(f));
            fill_rect(im, x, bottom, x + 1, bottom + 4, kAxis);
            const std::string s = std::to_string(f);
            draw_text(im, x - text_width(s, 1) / 2, ty, s, kText, 1);
        }
    }
    draw_text(im, right - text_width("FRAME", 1), height - 12, "FRAME", kText, 1);
    return im;
}

}  // namespace exot
