// The benchmark metrics on small hand-made sequences whose answers are worked out in the
// comments, in the standard and the upstream-compatible mode, and the per-sequence exit
// metrics of `exot eval`.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "tracker/eval/box_metrics.h"
#include "tracker/eval/dataset.h"
#include "tracker/eval/eval_files.h"
#include "tracker/eval/eval_summary.h"
#include "tracker/eval/exit_metrics.h"

using exot::Box;
using exot::BoxMetricsMode;

namespace {

const Box kAbsent{-1, -1, -1, -1};

bool near(double a, double b, double tol = 1e-12) { return std::fabs(a - b) <= tol; }

// Five frames, one absent:
//   frame  ground truth      prediction       IoU    centre error          normalised error
//   0      (0,0,10,10)       (50,50,5,5)      1      0 (forced to the ground truth)
//   1      (0,0,10,10)       (5,0,10,10)      1/3    |(9.5,4.5)-(4.5,4.5)| = 5     5/10 = 0.5
//   2      (10,10,20,10)     (10,10,20,10)    1      0                      0
//   3      absent            (0,0,5,5)        -      -                      -
//   4      (0,0,4,4)         (4,4,4,4)        0      |(5.5,5.5)-(1.5,1.5)| = 4*sqrt(2)   sqrt(1+1)
// IoU = intersection / union: frame 1 overlaps 5 x 10 = 50 of 100 + 100 - 50 = 150; frame 4
// only touches a corner.
std::vector<Box> gt5() { return {{0, 0, 10, 10}, {0, 0, 10, 10}, {10, 10, 20, 10}, kAbsent, {0, 0, 4, 4}}; }
std::vector<Box> pred5() { return {{50, 50, 5, 5}, {5, 0, 10, 10}, {10, 10, 20, 10}, {0, 0, 5, 5}, {4, 4, 4, 4}}; }

}  // namespace

TEST_CASE("IoU and centre errors of single boxes") {
    // 5 x 10 overlap of two 10 x 10 boxes: 50 / 150.
    CHECK(near(exot::box_iou({0, 0, 10, 10}, {5, 0, 10, 10}), 1.0 / 3));
    CHECK(near(exot::box_iou_pixels({0, 0, 10, 10}, {5, 0, 10, 10}), 1.0 / 3));
    // Disjoint and touching boxes: 0; identical boxes: 1 (toolkit: 100 / (100 + eps) rounds to 1).
    CHECK(exot::box_iou({0, 0, 4, 4}, {4, 4, 4, 4}) == 0);
    CHECK(exot::box_iou({0, 0, 4, 4}, {9, 9, 4, 4}) == 0);
    CHECK(exot::box_iou({3, 4, 10, 10}, {3, 4, 10, 10}) == 1);
    CHECK(exot::box_iou_pixels({0, 0, 4, 4}, {4, 4, 4, 4}) == 0);
    // Fractional boxes: pixel extents x .. x+w-1 give the same overlap as continuous ones,
    // (min(x + w) - max(x)) * (min(y + h) - max(y)) = 8.5 * 9 = 76.5 of 100 + 90 - 76.5.
    CHECK(near(exot::box_iou({0, 0, 10, 10}, {1.5, 1, 10, 9}), 76.5 / 113.5));
    CHECK(near(exot::box_iou_pixels({0, 0, 10, 10}, {1.5, 1, 10, 9}), 76.5 / 113.5));
    // A very thin ground truth: the toolkit divides by max(1, w), upstream by w itself.
    // Centres: pred (2 + 1.5, 0 + 1.5) = (3.5, 1.5), gt (0 - 0.25, 0 + 1.5) = (-0.25, 1.5).
    const Box thin{0, 0, 0.5, 4}, p{2, 0, 4, 4};
    CHECK(near(exot::center_error(p, thin), 3.75));
    CHECK(near(exot::normalized_center_error(p, thin), 7.5));           // 3.75 / 0.5
    CHECK(near(exot::toolkit_normalized_center_error(p, thin), 3.75));  // 3.75 / max(1, 0.5)
    // Both axes: offset (3, 4) on a 6 x 8 box -> (0.5, 0.5), length sqrt(0.5).
    CHECK(near(exot::center_error({3, 4, 6, 8}, {0, 0, 6, 8}), 5));
    CHECK(near(exot::normalized_center_error({3, 4, 6, 8}, {0, 0, 6, 8}), std::sqrt(0.5)));
    CHECK(near(exot::toolkit_normalized_center_error({3, 4, 6, 8}, {0, 0, 6, 8}), std::sqrt(0.5)));
}

TEST_CASE("threshold grids") {
    const auto o = exot::overlap_thresholds(), c = exot::center_thresholds(), n = exot::normalized_center_thresholds();
    REQUIRE(o.size() == 21);
    REQUIRE(c.size() == 51);
    REQUIRE(n.size() == 51);
    CHECK(o[exot::kOp50Index] == 0.5);
    CHECK(o[exot::kOp75Index] == 0.75);
    CHECK(o[20] == 1.0);
    CHECK(c[exot::kPrecision20Index] == 20);
    CHECK(n[exot::kNormPrecision20Index] == 0.2);
    CHECK(n[50] == 0.5);
}

TEST_CASE("standard metrics of the five-frame sequence") {
    const exot::BoxMetrics m = exot::sequence_box_metrics(pred5(), gt5());
    CHECK(m.frames == 5);
    CHECK(m.visible == 4);
    // IoUs {1, 1/3, 1, 0}: IoU > t holds for 3 of 4 up to t = 0.30 (7 thresholds), for 2 of 4
    // from 0.35 to 0.95 (13 thresholds), for none at t = 1.
    REQUIRE(m.success.size() == 21);
    for (size_t k = 0; k < 21; ++k) CHECK(m.success[k] == (k <= 6 ? 0.75 : k < 20 ? 0.5 : 0.0));
    CHECK(near(m.auc, (7 * 0.75 + 13 * 0.5) / 21));  // 11.75 / 21 = 0.5595
    CHECK(m.op50 == 0.5);
    CHECK(m.op75 == 0.5);
    // Centre errors {0, 5, 0, 5.66}: all within 20 px; 3 of 4 within 5 px, 2 of 4 within 4 px.
    CHECK(m.precision20 == 1.0);
    CHECK(m.precision[5] == 0.75);
    CHECK(m.precision[4] == 0.5);
    // Normalised {0, 0.5, 0, 1.41}: 2 of 4 within 0.20, 3 of 4 within 0.5.
    CHECK(m.norm_precision20 == 0.5);
    CHECK(m.norm_precision[50] == 0.75);
}

TEST_CASE("upstream mode: absent frames are hits of the centre curves, N stays the visible count") {
    const exot::BoxMetrics m = exot::sequence_box_metrics(pred5(), gt5(), BoxMetricsMode::Upstream);
    CHECK(m.visible == 4);
    // Integer boxes: truncation changes nothing, and pixel IoU equals the continuous one.
    CHECK(near(m.auc, 11.75 / 21));
    CHECK(m.op75 == 0.5);
    // The absent frame 3 counts as a hit at every threshold: (4 + 1) / 4 and (2 + 1) / 4.
    CHECK(m.precision20 == 1.25);
    CHECK(m.norm_precision20 == 0.75);
    CHECK(m.precision[0] == 0.75);  // frames 0 and 2 (error 0) plus the absent frame
}

TEST_CASE("upstream mode truncates boxes toward zero") {
    // gt (0,0,10,10) on 3 frames; predictions (1.9,0,10,10) and (-1.5,0,10,10).
    //   standard: overlaps 8.1 x 10 = 81 of 119 (0.681) and 8.5 x 10 = 85 of 115 (0.739)
    //   upstream: (1,0,10,10) and (-1,0,10,10): 90 of 110 (0.818) each (floor would give -2: 0.667)
    const std::vector<Box> gt = {{0, 0, 10, 10}, {0, 0, 10, 10}, {0, 0, 10, 10}};
    const std::vector<Box> pred = {{0, 0, 10, 10}, {1.9, 0, 10, 10}, {-1.5, 0, 10, 10}};
    const exot::BoxMetrics s = exot::sequence_box_metrics(pred, gt);
    const exot::BoxMetrics u = exot::sequence_box_metrics(pred, gt, BoxMetricsMode::Upstream);
    CHECK(near(s.op75, 1.0 / 3));  // only the first frame's IoU of 1 is above 0.75
    CHECK(u.op75 == 1.0);
    CHECK(s.success[14] == 2.0 / 3);  // t = 0.70: 0.739 passes, 0.681 does not
    CHECK(u.success[16] == 1.0);      // t = 0.80: both 0.818
    CHECK(u.success[17] == 1.0 / 3);  // t = 0.85
}

TEST_CASE("upstream mode replaces a zero-sized box by the previous one") {
    // gt (0,0,10,10) x 3; predictions: frame 1 (2,0,10,10), frame 2 (0,0,0,10).
    //   standard IoUs {1, 80/120, 0}; upstream {1, 2/3, 2/3} (frame 2 takes frame 1's box).
    const std::vector<Box> gt = {{0, 0, 10, 10}, {0, 0, 10, 10}, {0, 0, 10, 10}};
    const std::vector<Box> pred = {{0, 0, 10, 10}, {2, 0, 10, 10}, {0, 0, 0, 10}};
    // Standard: 2 of 3 above t up to 0.65 (14 thresholds), 1 of 3 from 0.70 to 0.95 (6): 34/63.
    CHECK(near(exot::sequence_box_metrics(pred, gt).auc, (14 * 2.0 / 3 + 6 * 1.0 / 3) / 21));
    // Upstream: all 3 up to 0.65, 1 of 3 from 0.70 to 0.95: (14 + 2) / 21.
    CHECK(near(exot::sequence_box_metrics(pred, gt, BoxMetricsMode::Upstream).auc, 16.0 / 21));
}

TEST_CASE("TREK-150 toolkit scores of the five-frame sequence") {
    const exot::Trek150Scores t = exot::trek150_scores(pred5(), gt5());
    CHECK(t.visible == 4);
    // SS: the same success curve as the standard AUC.
    CHECK(near(t.ss, 11.75 / 21));
    // NPS: toolkit-normalised errors {0, 0.5, 0, 1.41}: 2 of 4 within t < 0.5 (50 thresholds),
    // 3 of 4 at t = 0.5: (50 * 0.5 + 0.75) / 51.
    CHECK(near(t.nps, (50 * 0.5 + 0.75) / 51));
    // GSR: IoUs in order {1, 1/3, 1, 0}. For t = 0 .. 0.33 (34 thresholds) the first IoU <= t is
    // frame index 3 of 4 -> 0.75; for t = 0.34 .. 0.50 (17) it is index 1 -> 0.25.
    REQUIRE(t.gsr_curve.size() == 51);
    CHECK(t.gsr_curve[33] == 0.75);
    CHECK(t.gsr_curve[34] == 0.25);
    CHECK(near(t.gsr, (34 * 0.75 + 17 * 0.25) / 51));
    // A sequence never failing has GSR 1 (the "else 1.0" of the toolkit).
    const std::vector<Box> g = {{0, 0, 10, 10}, {0, 0, 10, 10}};
    CHECK(exot::trek150_scores(g, g).gsr == 1.0);
}

TEST_CASE("averages over sequences, all-absent sequences and bad input") {
    const exot::BoxMetrics a = exot::sequence_box_metrics(pred5(), gt5());
    // A second sequence tracked perfectly: success 1 up to 0.95, 0 at 1 -> AUC 20/21.
    const std::vector<Box> g = {{0, 0, 10, 10}, {2, 2, 8, 8}};
    const exot::BoxMetrics b = exot::sequence_box_metrics(g, g);
    CHECK(near(b.auc, 20.0 / 21));
    // A sequence without a visible frame has NaN metrics and does not count in the average.
    const std::vector<Box> none = {kAbsent, kAbsent};
    const exot::BoxMetrics c = exot::sequence_box_metrics(none, none);
    CHECK(c.visible == 0);
    CHECK(std::isnan(c.auc));
    CHECK(std::isnan(c.norm_precision20));
    const exot::BoxMetrics m = exot::average_box_metrics({a, b, c});
    CHECK(m.frames == 9);
    CHECK(m.visible == 6);
    CHECK(near(m.auc, (11.75 / 21 + 20.0 / 21) / 2));
    CHECK(near(m.op75, (0.5 + 1.0) / 2));
    CHECK(near(m.norm_precision20, (0.5 + 1.0) / 2));
    CHECK(std::isnan(exot::average_box_metrics({c}).auc));
    const exot::Trek150Scores t = exot::average_trek150_scores(
        {exot::trek150_scores(pred5(), gt5()), exot::trek150_scores(g, g), exot::trek150_scores(none, none)});
    CHECK(near(t.ss, (11.75 / 21 + 20.0 / 21) / 2));
    CHECK(near(t.gsr, ((34 * 0.75 + 17 * 0.25) / 51 + 1.0) / 2));

    CHECK_THROWS_AS(exot::sequence_box_metrics(pred5(), g), std::invalid_argument);
    std::vector<Box> bad = pred5();
    bad[1].w = NAN;
    CHECK_THROWS_AS(exot::sequence_box_metrics(bad, gt5()), std::invalid_argument);
    CHECK_THROWS_AS(exot::trek150_scores(bad, gt5()), std::invalid_argument);
    bad = pred5();
    bad[3].x = NAN;  // a non-finite box on an absent frame is not scored
    CHECK_NOTHROW(exot::sequence_box_metrics(bad, gt5()));
}

namespace {

// Six frames, initialised on frame 0:
//   frame  truth    S(x_hat)  conf  exit
//   1      present  0.9       0.9   0
//   2      present  0.8       0.6   0
//   3      absent   0.3       0.4   1
//   4      absent   0.85      0.7   0
//   5      present  0.7       0.2   1
exot::Sequence six_frames() {
    exot::Sequence s;
    s.name = "six";
    s.ground_truth = {{0, 0, 8, 8}, {0, 0, 8, 8}, {0, 0, 8, 8}, kAbsent, kAbsent, {0, 0, 8, 8}};
    s.frames.assign(6, "unused.png");
    return s;
}

exot::SequenceRun six_run() {
    exot::SequenceRun r;
    r.fingerprint.settings.exit_threshold = 0.55;
    const float nan = NAN;
    r.add({0, 0, 8, 8}, 1, nan, nan, nan, 0, 0.01);
    const float sp[5] = {0.9f, 0.8f, 0.3f, 0.85f, 0.7f}, cf[5] = {0.9f, 0.6f, 0.4f, 0.7f, 0.2f};
    const int ex[5] = {0, 0, 1, 0, 1};
    for (int i = 0; i < 5; ++i) r.add({0, 0, 8, 8}, cf[i], 0, sp[i], sp[i], ex[i], 0.01);
    return r;
}

}  // namespace

TEST_CASE("exit metrics of a sequence: EXOT's score and decision, the STARK baseline") {
    const exot::SequenceEval e = exot::evaluate_sequence(six_frames(), six_run(), BoxMetricsMode::Standard);
    CHECK(e.tracked == 5);
    CHECK(e.exot.present == 3);
    CHECK(e.exot.absent == 2);
    // Present {0.9, 0.8, 0.7} over absent {0.3, 0.85}: 4 of the 6 pairs ordered right.
    CHECK(near(e.exot.auroc, 4.0 / 6));
    // 95% TPR keeps ceil(0.95 * 3) = 3 present frames: phi = 0.7; absent >= 0.7: 0.85 -> 1 of 2.
    CHECK(e.exot.fpr95 == 0.5);
    // The tracker's flags: present frames kept 2 of 3 (frame 5 exits), absent kept 1 of 2 (frame 4).
    CHECK(near(e.exot.tpr, 2.0 / 3));
    CHECK(e.exot.fpr == 0.5);
    // conf: present {0.9, 0.6, 0.2} over absent {0.4, 0.7}: 3 of 6 pairs; phi = 0.2 keeps both
    // absent frames; conf > 0.5 keeps 0.9 and 0.6 of the present, 0.7 of the absent.
    CHECK(near(e.stark.auroc, 0.5));
    CHECK(e.stark.fpr95 == 1.0);
    CHECK(near(e.stark.tpr, 2.0 / 3));
    CHECK(e.stark.fpr == 0.5);
    CHECK(near(e.seconds, 0.05));
}

TEST_CASE("exit metrics in upstream mode: its swapped sets in frame order") {
    // Upstream's positives are the absent frames {0.3, 0.85}, its negatives the present ones
    // {0.9, 0.8, 0.7}. Its walk: 0.9 < 0.3? no -> tp 1; 0.9 < 0.85? no -> tp 0; then fp counts
    // down: tp = {2,1,0,0,0,0}, fp = {3,3,3,2,1,0}. TNR at the point closest to 95% TPR (the
    // first, tp/2 = 1): 1 - 3/3 = 0, so FPR = 1. Its ROC area: tpr falls only where fpr = 1 -> 0.
    const exot::SequenceEval e = exot::evaluate_sequence(six_frames(), six_run(), BoxMetricsMode::Upstream);
    CHECK(e.exot.fpr95 == 1.0);
    CHECK(e.exot.auroc == 0.0);
    // The decision rates do not depend on the mode.
    CHECK(near(e.exot.tpr, 2.0 / 3));
    CHECK(e.exot.fpr == 0.5);
}

TEST_CASE("frames before the initialisation frame are not scored; summaries average exit sequences only") {
    exot::Sequence s = six_frames();
    exot::SequenceRun r = six_run();
    // Frame 0 absent and untracked: initialised on frame 1, frame 1's scores no longer count.
    s.ground_truth[0] = kAbsent;
    r.init_frame = 1;
    r.exit[0] = -1;
    const exot::SequenceEval e = exot::evaluate_sequence(s, r, BoxMetricsMode::Standard);
    CHECK(e.tracked == 4);
    CHECK(e.exot.present == 2);  // frames 2 and 5
    CHECK(e.exot.absent == 2);   // frames 3 and 4
    // Present {0.8, 0.7} over absent {0.3, 0.85}: 2 of 4 pairs.
    CHECK(near(e.exot.auroc, 0.5));

    // A sequence without absent frames leaves the exit averages alone.
    exot::Sequence all = six_frames();
    all.name = "all";
    all.ground_truth[3] = all.ground_truth[4] = {0, 0, 8, 8};
    const exot::SequenceEval f = exot::evaluate_sequence(all, six_run(), BoxMetricsMode::Standard);
    CHECK(std::isnan(f.exot.auroc));
    const exot::EvalSummary sum = exot::summarize("", {e, f});
    CHECK(sum.exit_sequences == 1);
    CHECK(sum.exot.auroc == e.exot.auroc);
    CHECK(sum.exot.present == 2 + 5);
    CHECK(sum.exot.absent == 2);
    CHECK(sum.tracked == 9);
    CHECK_THROWS_AS(exot::evaluate_sequence(s, exot::SequenceRun{}, BoxMetricsMode::Standard), std::runtime_error);
}

TEST_CASE("upstream's STARK analysis: box curves over every frame (exclude_invalid_frames=False)") {
    const exot::BoxMetrics all = exot::sequence_box_metrics(pred5(), gt5(), BoxMetricsMode::UpstreamAllFrames);
    CHECK(all.visible == 4);
    CHECK(all.frames == 5);
    // The upstream curves above times 4 visible / 5 frames; the absent frame stays a hit of the centre curves.
    CHECK(near(all.auc, 11.75 / 21 * 4 / 5));
    CHECK(near(all.op75, 2.0 / 5));
    CHECK(near(all.precision20, 5.0 / 5));
    CHECK(near(all.norm_precision20, 3.0 / 5));
    // No visible frame: NaN as in the other modes (upstream cannot initialise there).
    const std::vector<Box> none = {kAbsent, kAbsent};
    CHECK(std::isnan(exot::sequence_box_metrics(none, none, BoxMetricsMode::UpstreamAllFrames).auc));
}

TEST_CASE("upstream mode: the STARK row on every frame and on its decision conf > 0.5 (results_new)") {
    // conf of frames 1..5: present {0.6, 0.9, 0.8}, absent {0.7, 0.2}. Upstream's walk over
    // conf itself (in = absent, out = present, frame order): 0.6 < 0.7 visits out first, so
    // tp = {2,2,1,0,0,0}, fp = {3,2,2,2,1,0} and its AUROC is 1/3. On the decision the scores are
    // present {1, 1, 1}, absent {1, 0}: 1 < 1 is false, tp = {2,1,0,0,0,0}, fp = {3,3,3,2,1,0}, AUROC 0.
    exot::SequenceRun r = six_run();
    const float cf[5] = {0.6f, 0.9f, 0.7f, 0.2f, 0.8f};
    for (int i = 0; i < 5; ++i) r.conf[size_t(i) + 1] = cf[i];
    CHECK(near(exot::upstream_fpr_auroc({0.6f, 0.9f, 0.8f}, {0.7f, 0.2f}).auroc, 1.0 / 3, 1e-7));
    const exot::SequenceEval up = exot::evaluate_sequence(six_frames(), r, BoxMetricsMode::Upstream);
    CHECK(up.stark.auroc == 0.0);
    CHECK(up.stark.fpr95 == 1.0);
    // The decision rates are the same as by default.
    const exot::SequenceEval st = exot::evaluate_sequence(six_frames(), r, BoxMetricsMode::Standard);
    CHECK(up.stark.tpr == st.stark.tpr);
    CHECK(up.stark.fpr == st.stark.fpr);
    // Box columns: EXOT's over the 4 visible frames, STARK's over all 6 (the boxes equal the truth).
    CHECK(near(up.box.auc, 20.0 / 21));
    CHECK(near(up.stark_box.auc, 20.0 / 21 * 4 / 6));
    CHECK(st.stark_box.auc == st.box.auc);
    const exot::EvalSummary sum = exot::summarize("", {up});
    CHECK(near(sum.stark_box.auc, up.stark_box.auc));
}

TEST_CASE("a sequence without absent frames and one with every frame absent, in both modes") {
    // No absent frame: upstream's calculate_auroc takes np.max of the empty "in" set and fails;
    // here the exit metrics are NaN and the sequence is left out of their averages.
    exot::Sequence vis = six_frames();
    vis.ground_truth[3] = vis.ground_truth[4] = {0, 0, 8, 8};
    // Every frame absent: nothing to start from, so nothing is tracked (init_frame = size).
    exot::Sequence gone = six_frames();
    gone.name = "gone";
    for (Box& b : gone.ground_truth) b = kAbsent;
    exot::SequenceRun none;
    none.init_frame = 6;
    for (int i = 0; i < 6; ++i) none.add(kAbsent, NAN, NAN, NAN, NAN, -1, 0);
    for (BoxMetricsMode mode : {BoxMetricsMode::Standard, BoxMetricsMode::Upstream}) {
        const exot::SequenceEval v = exot::evaluate_sequence(vis, six_run(), mode);
        CHECK(v.exot.absent == 0);
        CHECK(std::isnan(v.exot.auroc));
        CHECK(std::isnan(v.exot.fpr95));
        CHECK(std::isnan(v.stark.auroc));
        CHECK(std::isnan(v.exot.fpr));
        CHECK(std::isfinite(v.box.auc));
        const exot::SequenceEval g = exot::evaluate_sequence(gone, none, mode);
        CHECK(g.tracked == 0);
        CHECK(g.box.visible == 0);
        CHECK(std::isnan(g.box.auc));
        CHECK(std::isnan(g.stark_box.auc));
        CHECK(std::isnan(g.trek.ss));
        CHECK(std::isnan(g.exot.auroc));
        const exot::SequenceEval e = exot::evaluate_sequence(six_frames(), six_run(), mode);
        const exot::EvalSummary sum = exot::summarize("", {e, v, g});
        CHECK(sum.exit_sequences == 1);  // only six_frames has both kinds of frames
        CHECK(sum.exot.auroc == e.exot.auroc);
        CHECK(near(sum.box.auc, (e.box.auc + v.box.auc) / 2));  // the empty one does not count
        CHECK(sum.frames == 18);
        const std::string text = exot::format_summary(sum, mode != BoxMetricsMode::Standard);
        CHECK(text.find("3 sequences, 18 frames") != std::string::npos);
        // Only the empty sequence: every figure n/a, no failure.
        const exot::EvalSummary only = exot::summarize("", {g});
        CHECK(std::isnan(only.box.auc));
        CHECK(std::isnan(only.exot.auroc));
        CHECK(exot::format_summary(only, false).find("n/a") != std::string::npos);
    }
}
