// How well a tracker's boxes follow the ground truth on one sequence, computed as the
// benchmarks compute it: success (IoU) curves and their area, overlap precision at 0.5 and
// 0.75, centre-error precision at 20 px, normalised precision, and the TREK-150 toolkit's
// three scores (SS, NPS, GSR).
//
// Frames whose ground truth says the target is absent (box_present() is false) are not
// scored; the first frame's box is taken from the ground truth, as both upstream EXOT's
// analysis and the TREK-150 toolkit do (that is where the tracker was initialised).
//
// The modes of the benchmark metrics (the toolkit scores are the same in all):
// - Standard: the metrics over visible frames only, IoU of continuous boxes.
// - Upstream: EXOT's lib/test/analysis (extract_results.py with exclude_invalid_frames=True,
//   as tracking/analysis_results.py calls it for EXOT; plot_results.py) reproduced, quirks
//   included -- see sequence_box_metrics().
// - UpstreamAllFrames: the same with exclude_invalid_frames=False, as analysis_results.py
//   calls it for STARK: every curve divided by the number of frames, absent ones included.
// All fractions are in 0..1; a metric with no visible frame to average over is NaN.
#pragma once

#include <cstddef>
#include <vector>

#include "tracker/core/box.h"

namespace exot {

enum class BoxMetricsMode { Standard, Upstream, UpstreamAllFrames };

// IoU of boxes with continuous coordinates (area = w * h), exactly as the TREK-150 toolkit's
// rect_iou: intersection / (union + DBL_EPSILON), clipped to [0, 1].
double box_iou(const Box& a, const Box& b);

// IoU with pixel-inclusive extents (upstream pytracking calc_iou_overlap): a box covers
// x .. x + w - 1, so the intersection's side is min(right) - max(left) + 1 clamped at 0;
// union = w * h + w' * h' - intersection, no epsilon.
double box_iou_pixels(const Box& a, const Box& b);

// Distance between the centres (x + (w - 1) / 2, y + (h - 1) / 2).
double center_error(const Box& pred, const Box& gt);

// The centre offset divided per axis by the ground truth's w and h, then its length
// (upstream calc_err_center(normalized=True), as LaSOT normalises).
double normalized_center_error(const Box& pred, const Box& gt);

// The same, dividing by max(1, w) and max(1, h) (the TREK-150 toolkit's normalized_center_error).
double toolkit_normalized_center_error(const Box& pred, const Box& gt);

// Threshold grids of the curves.
std::vector<double> overlap_thresholds();            // 0, 0.05, ..., 1 (21 values, numpy linspace)
std::vector<double> center_thresholds();             // 0, 1, ..., 50 pixels
std::vector<double> normalized_center_thresholds();  // 0, 0.01, ..., 0.5 (51 values)

// Indices into those grids of the numbers reported.
constexpr size_t kOp50Index = 10, kOp75Index = 15, kPrecision20Index = 20, kNormPrecision20Index = 20;

struct BoxMetrics {
    size_t frames = 0;                   // frames in the sequence
    size_t visible = 0;                  // frames with the target in view: the curves' denominator
    std::vector<double> success;         // per overlap threshold t: #{visible, IoU > t} / visible
    std::vector<double> precision;       // per centre threshold: #{error <= t} / visible
    std::vector<double> norm_precision;  // per normalised threshold: #{normalised error <= t} / visible
    double auc = 0;                      // mean of the success curve (its area, as both toolkits compute it)
    double op50 = 0, op75 = 0;           // success at IoU thresholds 0.5 and 0.75
    double precision20 = 0;              // precision at 20 pixels
    double norm_precision20 = 0;         // normalised precision at 0.20 (P_norm)
};

// The TREK-150 toolkit's scores (toolkit/experiments/trek150.py report_ope): the curves are
// over the visible frames only, in frame order.
struct Trek150Scores {
    size_t visible = 0;
    std::vector<double> success_curve;  // IoU > t, t = linspace(0, 1, 21)
    std::vector<double> nps_curve;      // toolkit-normalised centre error <= t, t = linspace(0, 0.5, 51)
    std::vector<double> gsr_curve;      // t = linspace(0, 0.5, 51): j / visible for the first visible
                                        // frame j (counted among visible frames) whose IoU <= t, else 1
    double ss = 0;                      // success score: mean of success_curve
    double nps = 0;                     // normalised precision score: mean of nps_curve
    double gsr = 0;                     // generalised success robustness: mean of gsr_curve
};

// The benchmark metrics of one sequence. `pred` and `gt` hold one box per frame (sizes must
// match; std::invalid_argument otherwise or for a non-finite predicted box on a scored frame).
//
// Standard: IoU = box_iou, centre and normalised errors over visible frames, N = visible.
// Upstream (what EXOT's analysis computes on TREK-150 / RMOT):
//   - predicted boxes are truncated to integers (upstream saves them with astype(int));
//   - a predicted box with w == 0 or h == 0 after the first frame is replaced by the previous one;
//   - IoU = box_iou_pixels; success = IoU > t over visible frames, N = visible;
//   - centre and normalised errors of absent frames are set to -1, so they count as hits at
//     every threshold while N stays the visible count: precision and P_norm can exceed 1;
//   - the overlap grid is torch.arange(0, 1.05, 0.05) in float64 as extract_results.py builds
//     it (two values one ulp above i * 0.05; print_results reads OP75 from the 16th point) and
//     the normalised one arange(51) / 100.
// UpstreamAllFrames: as Upstream, but N = every frame of the sequence (absent frames then count
//   as misses in the success curve and as hits in the precision curves); NaN curves still when
//   no frame is visible.
BoxMetrics sequence_box_metrics(const std::vector<Box>& pred, const std::vector<Box>& gt,
                                BoxMetricsMode mode = BoxMetricsMode::Standard);

// The TREK-150 toolkit scores of one sequence (first box forced to the ground truth, absent
// frames skipped). Same size and finiteness rules.
Trek150Scores trek150_scores(const std::vector<Box>& pred, const std::vector<Box>& gt);

// Averages over sequences as both toolkits do: the mean curve over the sequences that have a
// visible frame, the reported numbers read from it (equal to the means of the per-sequence
// numbers). `frames` and `visible` become totals. All NaN when no sequence has a visible frame.
BoxMetrics average_box_metrics(const std::vector<BoxMetrics>& per_sequence);
Trek150Scores average_trek150_scores(const std::vector<Trek150Scores>& per_sequence);

}  // namespace exot
