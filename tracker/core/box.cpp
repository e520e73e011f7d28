#include "tracker/core/box.h"

#include <cmath>

namespace exot {

bool box_present(const Box& b) {
    return std::isfinite(b.x) && std::isfinite(b.y) && std::isfinite(b.w) && std::isfinite(b.h) && b.w > 0 && b.h > 0;
}

namespace {

// Python's built-in max(a, b) / min(a, b): the first argument wins unless the second
// compares strictly greater / smaller (so NaN never replaces a number in first place).
double py_max(double a, double b) { return b > a ? b : a; }
double py_min(double a, double b) { return b < a ? b : a; }

}  // namespace

double python_round(double v) {
    if (!std::isfinite(v)) return v;
    const double f = std::floor(v);
    const double frac = v - f;  // exact for doubles
    if (frac > 0.5) return f + 1.0;
    if (frac < 0.5) return f;
    return std::fmod(f, 2.0) == 0.0 ? f : f + 1.0;
}

Box map_box_back(const float pred[4], const Box& state, double resize_factor, int search_size) {
    // Tensor math in float32: the int and the Python float are cast to float32 operands.
    const float size_f = static_cast<float>(search_size);
    const float rf_f = static_cast<float>(resize_factor);
    double v[4];
    for (int i = 0; i < 4; ++i) v[i] = static_cast<double>((pred[i] * size_f) / rf_f);
    const double cx = v[0], cy = v[1], w = v[2], h = v[3];

    const double cx_prev = state.x + 0.5 * state.w;
    const double cy_prev = state.y + 0.5 * state.h;
    const double half_side = 0.5 * search_size / resize_factor;
    const double cx_real = cx + (cx_prev - half_side);
    const double cy_real = cy + (cy_prev - half_side);
    return Box{cx_real - 0.5 * w, cy_real - 0.5 * h, w, h};
}

Box clip_box(const Box& box, int frame_h, int frame_w, double margin) {
    const double W = frame_w, H = frame_h;
    double x1 = box.x, y1 = box.y;
    double x2 = x1 + box.w, y2 = y1 + box.h;
    x1 = py_min(py_max(0.0, x1), W - margin);
    x2 = py_min(py_max(margin, x2), W);
    y1 = py_min(py_max(0.0, y1), H - margin);
    y2 = py_min(py_max(margin, y2), H);
    const double w = py_max(margin, x2 - x1);
    const double h = py_max(margin, y2 - y1);
    return Box{x1, y1, w, h};
}

void center_offset(const Box& box, int frame_w, int frame_h, double* dx, double* dy) {
    *dx = (box.x + 0.5 * box.w) - 0.5 * frame_w;
    *dy = (box.y + 0.5 * box.h) - 0.5 * frame_h;
}

}  // namespace exot
