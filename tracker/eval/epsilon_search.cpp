#include "tracker/eval/epsilon_search.h"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace exot {
namespace {

// Pooled per-frame scores of a pass, frame order kept (sequence after sequence).
struct Pooled {
    std::vector<double> present, absent, avg_present, avg_absent;
};

Pooled pool(const std::vector<SequenceScores>& runs) {
    Pooled p;
    for (const SequenceScores& s : runs)
        for (size_t i = 0; i < s.score_perturbed.size(); ++i) {
            (s.present[i] ? p.present : p.absent).push_back(s.score_perturbed[i]);
            (s.present[i] ? p.avg_present : p.avg_absent).push_back(s.score_avg[i]);
        }
    return p;
}

}  // namespace

EpsilonPasses::EpsilonPasses(std::shared_ptr<const ExotWeights> weights, std::string weights_name,
                             const std::vector<Sequence>& sequences, int exit_window, int exit_hold,
                             double exit_threshold)
    : weights_(std::move(weights)),
      weights_name_(std::move(weights_name)),
      sequences_(sequences),
      exit_window_(exit_window),
      exit_hold_(exit_hold),
      exit_threshold_(exit_threshold) {}

const std::vector<SequenceScores>& EpsilonPasses::at(double epsilon) {
    auto it = passes_.find(epsilon);
    if (it != passes_.end()) return it->second;
    TrackerOptions o;
    o.epsilon = epsilon;
    o.exit_window = exit_window_;
    o.exit_hold = exit_hold_;
    o.exit_threshold = exit_threshold_;
    TrackingLoop tracker(weights_, o);
    if (!tracker.exit_aware())
        throw std::runtime_error(weights_name_ + ": the weights have no OOD head; there is no exit score to calibrate");
    std::vector<SequenceScores> runs;
    for (const Sequence& s : sequences_) runs.push_back(track_sequence_scores(tracker, s));
    return passes_.emplace(epsilon, std::move(runs)).first->second;
}

PassFrameCounts count_pass_frames(const std::vector<SequenceScores>& pass) {
    PassFrameCounts c;
    for (size_t i = 0; i < pass.size(); ++i) {
        const SequenceScores& s = pass[i];
        c.frames += s.score_perturbed.size();
        for (bool p : s.present) c.visible += p;
        if (std::isnan(mean_present_score(s))) c.without_visible.push_back(i);
    }
    return c;
}

double mean_visible_score(const std::vector<SequenceScores>& pass) {
    double sum = 0;
    size_t n = 0;
    for (const SequenceScores& s : pass) {
        const double m = mean_present_score(s);
        if (!std::isnan(m)) sum += m, ++n;
    }
    return n ? sum / static_cast<double>(n) : NAN;
}

ExitThresholdChoice choose_exit_threshold(const std::vector<SequenceScores>& pass, double visible_fraction) {
    const Pooled p = pool(pass);
    if (p.avg_present.empty()) throw std::runtime_error("no visible frame to place the exit threshold on");
    ExitThresholdChoice c;
    c.phi = present_threshold(p.avg_present, visible_fraction);
    c.auroc = auroc(p.present, p.absent);
    c.at_tpr95 = fpr_at_tpr(p.present, p.absent, 0.95);
    c.at_phi = rates_at(p.avg_present, p.avg_absent, c.phi);
    c.upstream = upstream_fpr_auroc(p.present, p.absent);
    c.has_absent = !p.absent.empty();
    return c;
}

SequenceSeparation sequence_separation(const SequenceScores& s) {
    std::vector<double> sp, sa;
    split_by_presence(s.score_perturbed, s.present, sp, sa);
    SequenceSeparation r;
    r.frames = s.score_perturbed.size();
    r.absent = sa.size();
    r.mean_visible = mean_present_score(s);
    r.auroc = auroc(sp, sa);
    r.fpr_at_tpr95 = fpr_at_tpr(sp, sa).fpr;
    r.upstream = upstream_fpr_auroc(sp, sa);
    return r;
}

}  // namespace exot
