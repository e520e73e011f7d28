#include "tracker/eval/calibration.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "tracker/io/image_codec.h"

namespace exot {

SequenceScores track_sequence_scores(TrackingLoop& tracker, const Sequence& seq) {
    SequenceScores s;
    s.name = seq.name;
    s.init_frame = seq.first_present();
    if (s.init_frame + 1 >= seq.size()) return s;
    try {
        tracker.initialize(load_image(seq.frames[s.init_frame]), seq.ground_truth[s.init_frame]);
        // FrameResult.score_avg is rounded to float; the exit decision compares its double
        // average with phi, so the same average is rebuilt here from the same inputs, and a
        // phi placed on these values splits frames exactly as the tracker will.
        ExitDecision avg(tracker.exit_decision().window(), tracker.exit_decision().threshold());
        for (size_t i = s.init_frame + 1; i < seq.size(); ++i) {
            const FrameResult r = tracker.track(load_image(seq.frames[i]));
            s.score_perturbed.push_back(r.score_perturbed);
            s.score_avg.push_back(r.non_finite ? avg.average() : avg.add(r.score_perturbed));
            s.present.push_back(seq.present(i));
            s.non_finite.push_back(r.non_finite);
        }
    } catch (const std::exception& e) {
        throw std::runtime_error("sequence " + seq.name + ": " + e.what());
    }
    return s;
}

double mean_present_score(const SequenceScores& s) {
    double sum = 0;
    size_t n = 0;
    for (size_t i = 0; i < s.score_perturbed.size(); ++i)
        if (s.present[i]) sum += s.score_perturbed[i], ++n;
    return n ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

EpsilonChoice pick_epsilon(const std::vector<double>& grid, const std::vector<double>& mean_scores, bool halve) {
    if (grid.empty() || grid.size() != mean_scores.size())
        throw std::invalid_argument("pick_epsilon: need one mean score per epsilon");
    EpsilonChoice c;
    bool found = false;
    for (size_t i = 0; i < grid.size(); ++i) {
        if (std::isnan(mean_scores[i])) continue;
        if (!found || mean_scores[i] > mean_scores[c.best]) c.best = i;  // strict: the first maximum wins
        found = true;
    }
    if (!found) throw std::invalid_argument("pick_epsilon: no epsilon has a score (no frame with the target in view)");
    c.best_epsilon = grid[c.best];
    c.epsilon = halve ? c.best_epsilon / 2 : c.best_epsilon;
    return c;
}

}  // namespace exot
