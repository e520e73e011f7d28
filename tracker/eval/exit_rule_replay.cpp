#include "tracker/eval/exit_rule_replay.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tracker/core/exit_decision.h"

namespace exot {

std::vector<bool> replay_exit_flags(const SequenceScores& s, const ExitRule& rule, double phi) {
    ExitDecision d(rule.window, phi, rule.frames_on, rule.frames_off);
    std::vector<bool> flags(s.score_perturbed.size());
    for (size_t i = 0; i < flags.size(); ++i) {
        const bool fed = i >= s.non_finite.size() || !s.non_finite[i];
        if (fed) d.add(s.score_perturbed[i]);
        flags[i] = d.exit();
    }
    return flags;
}

Rates pooled_decision_rates(const std::vector<SequenceScores>& pass, const ExitRule& rule, double phi) {
    size_t p = 0, a = 0, kept_p = 0, kept_a = 0;
    for (const SequenceScores& s : pass) {
        const std::vector<bool> flags = replay_exit_flags(s, rule, phi);
        for (size_t i = 0; i < flags.size(); ++i) {
            if (s.present[i]) ++p, kept_p += !flags[i];
            else ++a, kept_a += !flags[i];
        }
    }
    Rates r;
    r.threshold = phi;
    r.tpr = p ? static_cast<double>(kept_p) / static_cast<double>(p) : NAN;
    r.fpr = a ? static_cast<double>(kept_a) / static_cast<double>(a) : NAN;
    return r;
}

double choose_decision_threshold(const std::vector<SequenceScores>& pass, const ExitRule& rule, double target_tpr) {
    std::vector<double> candidates;
    bool any_present = false;
    for (const SequenceScores& s : pass) {
        ExitDecision d(rule.window, 0.0);
        for (size_t i = 0; i < s.score_perturbed.size(); ++i) {
            any_present = any_present || s.present[i];
            if (i < s.non_finite.size() && s.non_finite[i]) continue;
            candidates.push_back(d.add(s.score_perturbed[i]));
        }
    }
    if (!any_present) throw std::runtime_error("no visible frame to place the exit threshold on");
    if (candidates.empty()) throw std::runtime_error("no frame has a finite exit score to place the threshold on");
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    // The flag is constant for phi in (c[i-1], c[i]], so the answer is a candidate. At c[0]
    // no average is below phi: the flag never rises and the TPR is 1, which meets any target.
    size_t lo = 0, hi = candidates.size() - 1;  // invariant: candidates[lo] meets the target
    while (lo < hi) {
        const size_t mid = lo + (hi - lo + 1) / 2;
        if (pooled_decision_rates(pass, rule, candidates[mid]).tpr >= target_tpr) lo = mid;
        else hi = mid - 1;
    }
    return candidates[lo];
}

}  // namespace exot
