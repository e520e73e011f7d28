// The shipped demo model (models/exot-s.exot, trained by tools/train_demo.py) on one held-out
// sequence (data/demo/): it must still track and still flag the exit. The floors sit below
// the values measured when the model was committed (README, "Demo model"), with margin, so
// a kernel or tracker change that breaks tracking fails here while run-to-run noise does not.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <vector>

#include "tests/support/test_support.h"
#include "tracker/eval/dataset.h"
#include "tracker/eval/eval_summary.h"
#include "tracker/eval/exit_metrics.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/eval/sequence_runner.h"

using namespace exot;

namespace {

const char* kModel = EXOT_SOURCE_DIR "/models/exot-s.exot";
const char* kSequence = EXOT_SOURCE_DIR "/data/demo/belt-01-yellow_bowl";

// Measured when the model was committed, on this sequence: success AUC 0.723, ODIN exit
// AUROC 0.924 (the STARK-style confidence: 0.49). The floors leave about 0.1 of margin.
constexpr double kAucFloor = 0.62;
constexpr double kExitAurocFloor = 0.82;

}  // namespace

TEST_CASE("demo model: tracks the plate and flags its exit on a held-out sequence") {
    REQUIRE_MESSAGE(exot_test::file_exists(kModel), "missing " << kModel);
    const Sequence seq = read_sequence(kSequence);
    size_t absent = 0;
    for (size_t i = 0; i < seq.size(); ++i) absent += !seq.present(i);
    REQUIRE(absent > 0);  // the sequence has an exit, so the exit AUROC is defined

    TrackingLoop tracker(ExotWeights::load(kModel), TrackerOptions{});
    REQUIRE(tracker.exit_aware());
    const SequenceRun run = run_sequence(tracker, seq);
    const SequenceEval ev = evaluate_sequence(seq, run, BoxMetricsMode::Standard);
    MESSAGE("success AUC " << ev.box.auc << ", P_norm " << ev.box.norm_precision20 << ", ODIN exit AUROC "
                           << ev.exot.auroc << " (FPR@95 " << ev.exot.fpr95 << "), confidence exit AUROC "
                           << ev.stark.auroc);
    CHECK(ev.box.auc >= kAucFloor);
    CHECK(ev.exot.auroc >= kExitAurocFloor);
}

// Upstream's analysis of the same run on all of data/demo: EXOT's row over the visible frames
// (exclude_invalid_frames=True), STARK's over every frame (False, as upstream's STARK
// analysis): AUC 66.17% against 48.05% when the model was committed (README, Evaluation).
TEST_CASE("demo model, upstream-compatible: the STARK row's box columns count every frame") {
    TrackingLoop tracker(ExotWeights::load(kModel), TrackerOptions{});
    std::vector<SequenceEval> up;
    for (const Sequence& seq : read_trek150(EXOT_SOURCE_DIR "/data/demo")) {
        const SequenceRun run = run_sequence(tracker, seq);
        up.push_back(evaluate_sequence(seq, run, BoxMetricsMode::Upstream));
        // Per sequence: the same boxes, the curves divided by all frames instead of the visible ones.
        const SequenceEval& e = up.back();
        CHECK(e.stark_box.auc == doctest::Approx(e.box.auc * double(e.box.visible) / double(e.frames)).epsilon(1e-12));
    }
    const EvalSummary s = summarize("", up);
    MESSAGE("upstream-compatible AUC: EXOT row " << s.box.auc << ", STARK row " << s.stark_box.auc);
    CHECK(s.box.auc >= kAucFloor);
    CHECK(s.stark_box.auc < s.box.auc - 0.1);  // 176 of 600 frames absent
}
