#include "kernels/ops/soft_argmax.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "kernels/ops/softmax.h"

namespace exot {
namespace {

void check_args(int H, int W, const float* x, const float* y) {
    if (H <= 0 || W <= 0) throw std::invalid_argument("soft_argmax: H and W must be positive");
    if (!x || !y) throw std::invalid_argument("soft_argmax: x and y outputs are required");
}

}  // namespace

void soft_argmax(const float* scores, int H, int W, float cell, float* x, float* y, float* prob_out) {
    check_args(H, W, x, y);
    const int64_t n = int64_t(H) * W;
    std::vector<float> local;
    float* p = prob_out;
    if (!p) {
        local.resize(static_cast<size_t>(n));
        p = local.data();
    }
    softmax_rows(1, n, scores, p);
    // PyTorch multiplies p by float coordinates (col * cell) and sums; double sums keep the
    // result within an ulp of that for any summation order.
    double sx = 0.0, sy = 0.0;
    for (int r = 0; r < H; ++r) {
        const float cy = float(r) * cell;
        for (int c = 0; c < W; ++c) {
            const float pv = p[int64_t(r) * W + c];
            sx += double(pv * (float(c) * cell));
            sy += double(pv * cy);
        }
    }
    *x = float(sx);
    *y = float(sy);
}

void soft_argmax_reference(const float* scores, int H, int W, float cell, float* x, float* y, float* prob_out) {
    check_args(H, W, x, y);
    const int64_t n = int64_t(H) * W;
    double m = -INFINITY;
    for (int64_t i = 0; i < n; ++i) m = std::max(m, double(scores[i]));
    double sum = 0.0;
    for (int64_t i = 0; i < n; ++i) sum += std::exp(double(scores[i]) - m);
    double sx = 0.0, sy = 0.0;
    for (int64_t i = 0; i < n; ++i) {
        const double p = std::exp(double(scores[i]) - m) / sum;
        if (prob_out) prob_out[i] = float(p);
        sx += p * double(i % W) * double(cell);
        sy += p * double(i / W) * double(cell);
    }
    *x = float(sx);
    *y = float(sy);
}

}  // namespace exot
