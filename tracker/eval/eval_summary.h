// The evaluation of `exot eval`: per sequence, the box metrics (tracker/eval/box_metrics.h) and
// how well two presence scores flag the frames where the target is absent; then the summary
// over sequences, the Table II-shaped report and the JSON file.
//
// Exit metrics use the frames tracked after the initialisation frame, absent frames as
// negatives and "higher score = present":
// - EXOT: the per-frame ODIN score S(x_hat) for AUROC and FPR at 95% TPR; its decision is the
//   tracker's own exit flag (present = moving average >= phi).
// - STARK baseline: the template-update confidence (conf) per frame; its decision is
//   present = conf > 0.5, upstream's template-update rule.
// Standard mode: exit_metrics.h's auroc and fpr_at_tpr. Upstream mode: upstream_fpr_auroc
// (its swapped sets, frame order): auroc = its AUROC, fpr95 = 1 - its TNR; for STARK on the
// 0/1 decision conf > 0.5 rather than on conf, as upstream's STARK run scores it (its
// results_new: tracker.py run_sequence; results_old holds the walk on conf itself). The
// decision rates are the same in both modes. Per-sequence values are averaged over the
// sequences that have both absent and present tracked frames; a sequence without absent
// frames (where upstream's np.max over the empty set fails) or without present ones has NaN
// exit metrics and is left out of those averages.
//
// Box columns: the same boxes for both rows; in upstream mode the STARK row's are computed as
// upstream's analysis does for STARK (BoxMetricsMode::UpstreamAllFrames: over every frame,
// exclude_invalid_frames=False), the EXOT row's with exclude_invalid_frames=True.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "tracker/eval/box_metrics.h"
#include "tracker/eval/dataset.h"
#include "tracker/eval/eval_files.h"

namespace exot {

constexpr double kStarkConfidenceThreshold = 0.5;

struct ExitRates {
    size_t present = 0, absent = 0;  // tracked frames after initialisation
    double auroc = NAN;              // of the per-frame score
    double fpr95 = NAN;              // FPR at 95% TPR of the per-frame score
    double tpr = NAN;                // the binary decision: fraction of present frames called present
    double fpr = NAN;                //                      fraction of absent frames called present
};

struct SequenceEval {
    std::string name;
    size_t frames = 0;
    size_t tracked = 0;  // frames after the initialisation frame
    double seconds = 0;  // compute time of the tracked frames
    double exit_threshold = NAN;
    BoxMetrics box;
    BoxMetrics stark_box;  // = box, but over every frame in upstream mode
    Trek150Scores trek;
    ExitRates exot, stark;
};

// Throws std::runtime_error naming the sequence when `run` does not match it.
SequenceEval evaluate_sequence(const Sequence& seq, const SequenceRun& run, BoxMetricsMode mode);

struct EvalSummary {
    std::string name;  // the split ("auto", "human"), "" for a whole dataset
    std::vector<SequenceEval> sequences;
    BoxMetrics box;             // average_box_metrics
    BoxMetrics stark_box;       // the same over the sequences' stark_box
    Trek150Scores trek;         // average_trek150_scores
    ExitRates exot, stark;      // means over `exit_sequences`; present / absent are totals
    size_t exit_sequences = 0;  // sequences with absent and present tracked frames
    size_t frames = 0, tracked = 0;
    double seconds = 0;
    double fps() const { return seconds > 0 ? static_cast<double>(tracked) / seconds : NAN; }
};

EvalSummary summarize(const std::string& name, std::vector<SequenceEval> sequences);

// The report in the shape of the EXOT paper's Table II (FPR at 95% TPR, AUROC, AUC, OP75,
// P_norm, in percent) for the STARK baseline and EXOT, then the decision rates, OP50,
// precision and the TREK-150 toolkit scores.
std::string format_summary(const EvalSummary& s, bool upstream);
// One line per sequence.
std::string format_sequence_table(const EvalSummary& s);

// The JSON summary: {"dataset", "mode", "overall": {...}, "sequences": {name: {...}},
// "splits": {split: {"overall", "sequences"}}} (splits only when there are several). Metric
// keys: auc, op50, op75, precision, norm_precision, ss, nps, gsr, auroc, fpr, tpr_at_phi,
// fpr_at_phi, "stark": {auroc, fpr, tpr_at_decision, fpr_at_decision, auc, op75,
// norm_precision (its box columns)}, as fractions; NaN is
// null; also the curves (success_curve, precision_curve, norm_precision_curve, gsr_curve).
std::string eval_json(const std::string& dataset, bool upstream, const EvalSummary& all,
                      const std::vector<EvalSummary>& splits);

}  // namespace exot
