// The search of `exot calibrate`: one tracking pass over the annotated sequences per ODIN step
// epsilon (kept, so the chosen one is not tracked twice), the mean exit score over visible
// frames that picks epsilon (tracker/eval/calibration.h), then the exit threshold phi on the
// chosen pass and how well it separates visible from absent frames.
#pragma once

#include <cmath>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "tracker/eval/calibration.h"
#include "tracker/eval/dataset.h"
#include "tracker/eval/exit_metrics.h"

namespace exot {

// Tracking passes, one per epsilon, each run once on first request.
class EpsilonPasses {
public:
    // `weights_name` names the weights in messages. exit_window, exit_hold and exit_threshold
    // (which the hold compares with; NaN: the file's) as TrackerOptions.
    EpsilonPasses(std::shared_ptr<const ExotWeights> weights, std::string weights_name,
                  const std::vector<Sequence>& sequences, int exit_window, int exit_hold,
                  double exit_threshold = NAN);

    // The exit scores of every sequence tracked with `epsilon`, in sequence order. Throws
    // std::runtime_error when the weights have no OOD head.
    const std::vector<SequenceScores>& at(double epsilon);

private:
    std::shared_ptr<const ExotWeights> weights_;
    std::string weights_name_;
    const std::vector<Sequence>& sequences_;
    int exit_window_, exit_hold_;
    double exit_threshold_;
    std::map<double, std::vector<SequenceScores>> passes_;
};

// Frames of a pass (after each sequence's initialisation frame) and the sequences that have no
// visible frame there: they do not count for epsilon.
struct PassFrameCounts {
    size_t frames = 0, visible = 0;
    std::vector<size_t> without_visible;  // indices into the pass
};
PassFrameCounts count_pass_frames(const std::vector<SequenceScores>& pass);

// Mean over sequences of mean_present_score (sequences without visible frames left out); NaN
// when no sequence counts.
double mean_visible_score(const std::vector<SequenceScores>& pass);

// phi on a pass, pooled over its sequences, and the separation figures at it.
struct ExitThresholdChoice {
    double phi = 0;           // largest threshold keeping `visible_fraction` of visible moving averages
    double auroc = 0;         // of per-frame S(x_hat)
    Rates at_tpr95;           // per-frame S(x_hat) at 95% TPR
    Rates at_phi;             // the moving average at phi
    UpstreamOodMetrics upstream;
    bool has_absent = false;  // AUROC and FPR need absent frames
};
// Throws std::runtime_error when the pass has no visible frame.
ExitThresholdChoice choose_exit_threshold(const std::vector<SequenceScores>& pass, double visible_fraction = 0.95);

// Per-sequence separation of visible from absent frames by S(x_hat).
struct SequenceSeparation {
    size_t frames = 0, absent = 0;
    double mean_visible = 0, auroc = 0, fpr_at_tpr95 = 0;
    UpstreamOodMetrics upstream;
};
SequenceSeparation sequence_separation(const SequenceScores& s);

}  // namespace exot
