// How well a presence score separates frames where the target is in view ("present") from
// frames where it is not ("absent"). Every score here is "higher = target present", like the
// OOD score S(x_hat) and its moving average; the tracker exits when the average is below its
// threshold phi, so a frame is *predicted present* exactly when its score is >= phi.
//
// Two families:
// - Our definitions (auroc, present_threshold, rates_at, fpr_at_tpr): present frames are the
//   positives, ties count half, and every threshold is one the tracker could use as phi.
// - upstream_fpr_auroc: the upstream EXOT evaluation reproduced step by step, quirks
//   included, so numbers can be compared with upstream's logs.
//
// Scores must not be NaN (std::invalid_argument). A metric whose definition needs a set that
// is empty comes back as NaN.
#pragma once

#include <cstddef>
#include <vector>

namespace exot {

// Splits scores by ground truth: present[i] true -> into `present`, else into `absent`,
// keeping frame order (upstream's computation depends on it). Sizes must match.
void split_by_presence(const std::vector<double>& scores, const std::vector<bool>& present,
                       std::vector<double>& present_scores, std::vector<double>& absent_scores);

// Area under the ROC curve with present frames as positives, computed as the Mann-Whitney
// statistic: P(s_present > s_absent) + 0.5 * P(s_present == s_absent) over all pairs.
// 1 = perfect separation, 0.5 = chance. NaN when either set is empty.
double auroc(const std::vector<double>& present, const std::vector<double>& absent);

// The threshold that keeps a fraction >= `tpr` of the present scores at or above it: the
// largest t with #{present >= t} >= ceil(tpr * P). It is always one of the present scores
// (the k-th largest, k = ceil(tpr * P), k >= 1), so it is well defined with ties: for
// tpr = 0.95 and 20 present scores it is the 19th largest. NaN when `present` is empty;
// std::invalid_argument unless 0 < tpr <= 1.
double present_threshold(const std::vector<double>& present, double tpr = 0.95);

struct Rates {
    double threshold = 0;  // phi: predicted present = score >= phi
    double tpr = 0;        // #{present >= phi} / P   (NaN when P == 0)
    double fpr = 0;        // #{absent >= phi} / A    (NaN when A == 0)
};

// TPR and FPR when "present" is predicted for score >= phi (the tracker's rule: exit = avg < phi).
Rates rates_at(const std::vector<double>& present, const std::vector<double>& absent, double phi);

// FPR at `tpr` TPR: the rates at phi = present_threshold(present, tpr). The TPR reported can
// exceed `tpr` when scores tie at the threshold.
Rates fpr_at_tpr(const std::vector<double>& present, const std::vector<double>& absent, double tpr = 0.95);

// What the upstream EXOT evaluation (lib/test/evaluation/tracker.py: metric / calculate_auroc,
// called from run_odintest with visgt = target_visible) computes, reproduced exactly:
// - The sets are swapped: upstream's "in" set (its positives) is the frames with
//   target_visible == 0, i.e. the ABSENT frames, and its "out" set the present frames. For a
//   good detector (present scores high) its AUROC is therefore near 0, not near 1.
// - Its `x.sort()` on (N, 1) arrays sorts along an axis of length 1, i.e. does nothing: the
//   merge walk below runs over the scores in FRAME ORDER, not sorted order (sort_first = true
//   sorts ascending first, which is what the code was meant to do).
// The walk: tp = |in|, fp = |out|; repeatedly compare the next unvisited out score o with the
// next unvisited in score i: o < i -> visit o (fp -= 1), else visit i (tp -= 1); when one set
// is used up the other counts down to 0. This gives |in| + |out| + 1 (tp, fp) points.
struct UpstreamOodMetrics {
    // 1 - fp[j] / |out| at the first j minimising |tp[j] / |in| - 0.95| (upstream's "TNR").
    double tnr = 0;
    // -trapz(1 - fpr, tpr) over tpr = [1, tp / |in|, 0], fpr = [1, fp / |out|, 0], the sum in
    // numpy's pairwise order (upstream's "AUROC").
    double auroc = 0;
    // out[n - 1] for the number n of out scores visited when the walk stopped, with Python's
    // wrap-around (n == 0 -> the last out score): upstream's `neg_threshold`, the threshold its
    // run_odintest applies as objconf >= neg_threshold.
    double neg_threshold = 0;
    std::vector<long> tp, fp;  // the walk's counts, |in| + |out| + 1 entries
};

// present / absent in frame order. All fields NaN (and tp, fp empty) when either set is
// empty (upstream fails or returns nothing there).
UpstreamOodMetrics upstream_fpr_auroc(const std::vector<double>& present, const std::vector<double>& absent,
                                      bool sort_first = false);

// numpy's float64 add.reduce (pairwise, 8 accumulators, blocks of 128), bit for bit.
double numpy_sum(const double* a, size_t n);

}  // namespace exot
