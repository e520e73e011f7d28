// Calibration of the exit decision on annotated sequences: the ODIN step epsilon that makes
// S(x_hat) highest on frames where the target is in view (ODIN's rule: the perturbation
// should lift in-distribution scores most), then the threshold phi on the moving average.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "tracker/eval/dataset.h"
#include "tracker/core/tracking_loop.h"

namespace exot {

// Exit scores of one sequence tracked from its first present ground-truth box; one entry per
// frame after that initialisation frame.
struct SequenceScores {
    std::string name;
    std::vector<double> score_perturbed;  // S(x_hat)
    std::vector<double> score_avg;        // its moving average in double, exactly as the tracker's
                                          // ExitDecision compares it with phi
    std::vector<bool> present;            // ground truth: target in view
    std::vector<bool> non_finite;         // the network gave NaN/Inf: the exit decision was not fed
    size_t init_frame = 0;                // index of the initialisation frame in the sequence
};

// Tracks `seq` with `tracker` (re-initialised here). A sequence without a present box, or
// whose only present box is its last frame, gives empty scores. Errors name the sequence.
SequenceScores track_sequence_scores(TrackingLoop& tracker, const Sequence& seq);

// Mean of score_perturbed over the present frames; NaN when there is none.
double mean_present_score(const SequenceScores& s);

struct EpsilonChoice {
    size_t best = 0;         // index into the grid of the highest mean score (first on ties)
    double best_epsilon = 0; // grid[best]
    double epsilon = 0;      // the chosen step: best_epsilon, or best_epsilon / 2 with halving
};

// Argmax of `mean_scores` (NaN entries never win); std::invalid_argument for mismatched or
// empty inputs or when every mean is NaN. Upstream (running.py run_epsilon) takes the min of
// the mean of -max f' -- the same argmax -- and then halves it.
EpsilonChoice pick_epsilon(const std::vector<double>& grid, const std::vector<double>& mean_scores, bool halve);

}  // namespace exot
