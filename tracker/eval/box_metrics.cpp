#include "tracker/eval/box_metrics.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "tracker/eval/dataset.h"

namespace exot {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void check_sizes(const std::vector<Box>& pred, const std::vector<Box>& gt, const char* what) {
    if (pred.size() != gt.size())
        throw std::invalid_argument(std::string(what) + ": " + std::to_string(pred.size()) + " predicted boxes for " +
                                    std::to_string(gt.size()) + " ground-truth boxes");
}

bool finite_box(const Box& b) {
    return std::isfinite(b.x) && std::isfinite(b.y) && std::isfinite(b.w) && std::isfinite(b.h);
}

void check_finite(const Box& b, size_t frame, const char* what) {
    if (!finite_box(b))
        throw std::invalid_argument(std::string(what) + ": the predicted box of frame " + std::to_string(frame) +
                                    " is not finite");
}

double mean(const std::vector<double>& v) {
    if (v.empty()) return kNaN;
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
}

double at_or_nan(const std::vector<double>& v, size_t i) { return i < v.size() ? v[i] : kNaN; }

// Fraction per threshold t of `values` with pass(value, t), over `denominator` frames, plus
// `extra_hits` frames that pass every threshold.
template <class Pass>
std::vector<double> curve(const std::vector<double>& values, const std::vector<double>& thresholds, size_t extra_hits,
                          size_t denominator, Pass pass) {
    std::vector<double> c(thresholds.size(), kNaN);
    if (denominator == 0) return c;
    for (size_t k = 0; k < thresholds.size(); ++k) {
        size_t hits = extra_hits;
        for (double v : values) hits += pass(v, thresholds[k]);
        c[k] = static_cast<double>(hits) / static_cast<double>(denominator);
    }
    return c;
}

bool above(double v, double t) { return v > t; }
bool at_most(double v, double t) { return v <= t; }

std::vector<double> grid(size_t n, double step) {
    std::vector<double> g(n);
    for (size_t i = 0; i < n; ++i) g[i] = static_cast<double>(i) * step;
    return g;
}

// Upstream's torch.arange(0.0, 1.05, 0.05) in float64 (torch 1.13), the grid extract_results
// compares the IoUs with: i * 0.05 except at i = 13 and 15, where it lands one ulp higher
// (0.6500000000000001, 0.7500000000000001). print_results rebuilds it in float32, where those
// are 0.65 and 0.75 again, so its "== 0.75" reads OP75 from the 16th point (kOp75Index).
std::vector<double> upstream_overlap_thresholds() {
    std::vector<double> g = grid(21, 0.05);
    g[13] = std::nextafter(g[13], 1.0);
    g[15] = std::nextafter(g[15], 1.0);
    return g;
}

// Upstream's torch.arange(0, 51) / 100.0.
std::vector<double> upstream_normalized_thresholds() {
    std::vector<double> g(51);
    for (size_t i = 0; i < g.size(); ++i) g[i] = static_cast<double>(i) / 100.0;
    return g;
}

void finish(BoxMetrics& m) {
    m.auc = mean(m.success);  // NaN when the curve is (no visible frame)
    m.op50 = at_or_nan(m.success, kOp50Index);
    m.op75 = at_or_nan(m.success, kOp75Index);
    m.precision20 = at_or_nan(m.precision, kPrecision20Index);
    m.norm_precision20 = at_or_nan(m.norm_precision, kNormPrecision20Index);
}

// Elementwise mean of curves (all the same length), NaN when there is none.
std::vector<double> mean_curve(const std::vector<const std::vector<double>*>& curves, size_t length) {
    std::vector<double> m(length, kNaN);
    if (curves.empty()) return m;
    for (size_t k = 0; k < length; ++k) {
        double s = 0;
        for (const std::vector<double>* c : curves) s += (*c)[k];
        m[k] = s / static_cast<double>(curves.size());
    }
    return m;
}

}  // namespace

double box_iou(const Box& a, const Box& b) {
    const double x1 = std::max(a.x, b.x), y1 = std::max(a.y, b.y);
    const double x2 = std::min(a.x + a.w, b.x + b.w), y2 = std::min(a.y + a.h, b.y + b.h);
    const double inter = std::max(x2 - x1, 0.0) * std::max(y2 - y1, 0.0);
    const double uni = a.w * a.h + b.w * b.h - inter;
    return std::min(std::max(inter / (uni + DBL_EPSILON), 0.0), 1.0);
}

double box_iou_pixels(const Box& a, const Box& b) {
    const double l = std::max(a.x, b.x), t = std::max(a.y, b.y);
    const double r = std::min(a.x + a.w - 1.0, b.x + b.w - 1.0), btm = std::min(a.y + a.h - 1.0, b.y + b.h - 1.0);
    const double inter = std::max(r - l + 1.0, 0.0) * std::max(btm - t + 1.0, 0.0);
    return inter / (a.w * a.h + b.w * b.h - inter);
}

double center_error(const Box& pred, const Box& gt) {
    const double dx = (pred.x + 0.5 * (pred.w - 1.0)) - (gt.x + 0.5 * (gt.w - 1.0));
    const double dy = (pred.y + 0.5 * (pred.h - 1.0)) - (gt.y + 0.5 * (gt.h - 1.0));
    return std::sqrt(dx * dx + dy * dy);
}

double normalized_center_error(const Box& pred, const Box& gt) {
    // Each centre divided by the ground truth's size before subtracting, as upstream does.
    const double dx = (pred.x + 0.5 * (pred.w - 1.0)) / gt.w - (gt.x + 0.5 * (gt.w - 1.0)) / gt.w;
    const double dy = (pred.y + 0.5 * (pred.h - 1.0)) / gt.h - (gt.y + 0.5 * (gt.h - 1.0)) / gt.h;
    return std::sqrt(dx * dx + dy * dy);
}

double toolkit_normalized_center_error(const Box& pred, const Box& gt) {
    const double dx = ((pred.x + (pred.w - 1.0) / 2) - (gt.x + (gt.w - 1.0) / 2)) / std::max(1.0, gt.w);
    const double dy = ((pred.y + (pred.h - 1.0) / 2) - (gt.y + (gt.h - 1.0) / 2)) / std::max(1.0, gt.h);
    return std::sqrt(dx * dx + dy * dy);
}

std::vector<double> overlap_thresholds() { return grid(21, 0.05); }
std::vector<double> center_thresholds() { return grid(51, 1.0); }
std::vector<double> normalized_center_thresholds() { return grid(51, 0.01); }

BoxMetrics sequence_box_metrics(const std::vector<Box>& pred_in, const std::vector<Box>& gt, BoxMetricsMode mode) {
    check_sizes(pred_in, gt, "sequence_box_metrics");
    const bool upstream = mode != BoxMetricsMode::Standard;
    std::vector<Box> pred = pred_in;
    if (upstream) {
        for (Box& b : pred) b = Box{std::trunc(b.x), std::trunc(b.y), std::trunc(b.w), std::trunc(b.h)};
        // Upstream replaces zero-sized boxes before forcing the first one to the ground truth.
        for (size_t i = 1; i < pred.size(); ++i)
            if ((pred[i].w == 0 || pred[i].h == 0) && finite_box(gt[i])) pred[i] = pred[i - 1];
    }
    if (!pred.empty()) pred[0] = gt[0];

    BoxMetrics m;
    m.frames = gt.size();
    std::vector<double> ious, errors, norm_errors;
    size_t absent = 0;
    for (size_t i = 0; i < gt.size(); ++i) {
        if (!box_present(gt[i])) {
            ++absent;
            continue;
        }
        check_finite(pred[i], i, "sequence_box_metrics");
        ious.push_back(upstream ? box_iou_pixels(pred[i], gt[i]) : box_iou(pred[i], gt[i]));
        errors.push_back(center_error(pred[i], gt[i]));
        norm_errors.push_back(normalized_center_error(pred[i], gt[i]));
    }
    m.visible = ious.size();
    // Upstream sets the centre errors of absent frames to -1: a hit at every threshold.
    const size_t absent_hits = upstream ? absent : 0;
    const size_t n = mode == BoxMetricsMode::UpstreamAllFrames && m.visible ? m.frames : m.visible;
    m.success = curve(ious, upstream ? upstream_overlap_thresholds() : overlap_thresholds(), 0, n, above);
    m.precision = curve(errors, center_thresholds(), absent_hits, n, at_most);
    m.norm_precision = curve(norm_errors, upstream ? upstream_normalized_thresholds() : normalized_center_thresholds(),
                             absent_hits, n, at_most);
    finish(m);
    return m;
}

Trek150Scores trek150_scores(const std::vector<Box>& pred_in, const std::vector<Box>& gt) {
    check_sizes(pred_in, gt, "trek150_scores");
    std::vector<Box> pred = pred_in;
    if (!pred.empty()) pred[0] = gt[0];
    std::vector<double> ious, nce;
    for (size_t i = 0; i < gt.size(); ++i) {
        if (!box_present(gt[i])) continue;
        check_finite(pred[i], i, "trek150_scores");
        ious.push_back(box_iou(pred[i], gt[i]));
        nce.push_back(toolkit_normalized_center_error(pred[i], gt[i]));
    }
    Trek150Scores s;
    s.visible = ious.size();
    const std::vector<double> t_iou = grid(21, 0.05), t_half = grid(51, 0.01);
    s.success_curve = curve(ious, t_iou, 0, s.visible, above);
    s.nps_curve = curve(nce, t_half, 0, s.visible, at_most);
    s.gsr_curve.assign(t_half.size(), kNaN);
    if (s.visible > 0)
        for (size_t k = 0; k < t_half.size(); ++k) {
            // The extent tracked before the first failure (IoU <= t), as a fraction of the visible frames.
            size_t j = 0;
            while (j < ious.size() && ious[j] > t_half[k]) ++j;
            s.gsr_curve[k] = j < ious.size() ? static_cast<double>(j) / static_cast<double>(s.visible) : 1.0;
        }
    s.ss = s.visible ? mean(s.success_curve) : kNaN;
    s.nps = s.visible ? mean(s.nps_curve) : kNaN;
    s.gsr = s.visible ? mean(s.gsr_curve) : kNaN;
    return s;
}

BoxMetrics average_box_metrics(const std::vector<BoxMetrics>& per_sequence) {
    BoxMetrics m;
    std::vector<const std::vector<double>*> succ, prec, norm;
    for (const BoxMetrics& s : per_sequence) {
        m.frames += s.frames;
        m.visible += s.visible;
        if (s.visible == 0) continue;
        succ.push_back(&s.success);
        prec.push_back(&s.precision);
        norm.push_back(&s.norm_precision);
    }
    m.success = mean_curve(succ, overlap_thresholds().size());
    m.precision = mean_curve(prec, center_thresholds().size());
    m.norm_precision = mean_curve(norm, normalized_center_thresholds().size());
    finish(m);
    return m;
}

Trek150Scores average_trek150_scores(const std::vector<Trek150Scores>& per_sequence) {
    Trek150Scores a;
    std::vector<const std::vector<double>*> succ, nps, gsr;
    for (const Trek150Scores& s : per_sequence) {
        a.visible += s.visible;
        if (s.visible == 0) continue;
        succ.push_back(&s.success_curve);
        nps.push_back(&s.nps_curve);
        gsr.push_back(&s.gsr_curve);
    }
    a.success_curve = mean_curve(succ, 21);
    a.nps_curve = mean_curve(nps, 51);
    a.gsr_curve = mean_curve(gsr, 51);
    a.ss = succ.empty() ? kNaN : mean(a.success_curve);
    a.nps = succ.empty() ? kNaN : mean(a.nps_curve);
    a.gsr = succ.empty() ? kNaN : mean(a.gsr_curve);
    return a;
}

}  // namespace exot
