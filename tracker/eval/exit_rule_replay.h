// The tracker's exit decision replayed on recorded scores, for any threshold: what `exot
// calibrate` optimises must be exactly the flag `exot track` raises and `exot eval` scores.
//
// The tracker (tracker/core/tracking_loop.cpp) feeds every finite frame's S(x_hat) to an
// ExitDecision (moving average over `window` frames, flag up after `frames_on` consecutive
// averages below phi, down after `frames_off` at or above); a frame whose network output was
// not finite is not fed and keeps the previous flag. The frames tracked do not depend on phi
// (the search-state hold compares with its own threshold, recorded with the scores), so one
// tracking pass gives the flags of every phi.
#pragma once

#include <vector>

#include "tracker/eval/calibration.h"
#include "tracker/eval/exit_metrics.h"

namespace exot {

struct ExitRule {
    int window = 1;
    int frames_on = 1, frames_off = 1;
};

// The flag per frame of `s` (1 = the tracker says absent) with threshold `phi`.
std::vector<bool> replay_exit_flags(const SequenceScores& s, const ExitRule& rule, double phi);

// The flag's rates pooled over every frame of the pass: TPR = present frames called present
// (flag down) / present frames, FPR likewise over absent frames (NaN for an empty set).
Rates pooled_decision_rates(const std::vector<SequenceScores>& pass, const ExitRule& rule, double phi);

// The largest phi whose pooled decision TPR is >= `target_tpr`: a moving average the pass
// produced (the flag changes only there), found by bisection (a higher phi never lowers the
// flag anywhere, so the TPR falls with phi). Throws std::runtime_error without a present frame.
double choose_decision_threshold(const std::vector<SequenceScores>& pass, const ExitRule& rule, double target_tpr);

}  // namespace exot
