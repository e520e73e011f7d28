// `exot eval` end to end with the tiny model on a generated TREK-150-style root (two
// sequences of 12 frames, one with absent frames) and an RMOT-223-style root with its two
// splits: the result files in the toolkits' format, the JSON summary (checked against the
// metrics recomputed here from the written files), --jobs 2 giving the same summary as
// --jobs 1, the upstream-compatible mode, and exit code 2 for bad usage.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/cli_runner.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/synthetic_sequence.h"
#include "tests/support/test_support.h"
#include "tracker/eval/box_metrics.h"
#include "tracker/eval/dataset.h"
#include "tracker/eval/eval_files.h"
#include "tracker/eval/run_fingerprint.h"

namespace fs = std::filesystem;

namespace {

using namespace exot_test;

constexpr int kFrames = 12, kW = 96, kH = 72, kSide = 16;
int object_x(int i) { return 20 + 3 * i; }
int object_y(int i) { return 24 + (i % 4); }

const ScratchDir scratch("eval_cli");

// A textured square moving over a noisy gradient; frames where `visible` is false show no
// square and are annotated -1,-1,-1,-1. `skip_first_gt_line` leaves out frame 0's line, as in
// RMOT files without a line for the first frame.
void make_sequence(const std::string& dir, uint32_t seed, bool (*visible)(int), bool skip_first_gt_line = false) {
    SyntheticSequence seq;
    seq.frames = kFrames;
    seq.width = kW;
    seq.height = kH;
    seq.side = kSide;
    seq.seed = seed;
    seq.x = object_x;
    seq.y = object_y;
    seq.visible = visible;
    seq.omit_first_gt_line = skip_first_gt_line;
    write_trek_sequence(dir, seq);
}

bool always(int) { return true; }
bool gap(int i) { return i < 5 || i > 7; }  // frames 5, 6, 7: the target is out of view

std::string trek_root() {
    const std::string root = scratch.path() + "/trek";
    if (!fs::exists(root)) {
        make_sequence(root + "/seqA", 11, always);
        make_sequence(root + "/seqB", 22, gap);
    }
    return root;
}

std::string rmot_root() {
    const std::string root = scratch.path() + "/rmot";
    if (!fs::exists(root)) {
        make_sequence(root + "/auto/robot1", 33, gap, true);
        make_sequence(root + "/human/person1", 44, gap);
    }
    return root;
}

// The number after the first `"key": ` at or after `from` in `json` (NaN for null / missing).
double json_value(const std::string& json, const std::string& key, size_t from = 0) {
    const size_t p = json.find("\"" + key + "\": ", from);
    if (p == std::string::npos) return NAN;
    const char* s = json.c_str() + p + key.size() + 4;
    if (std::string(s, 4) == "null") return NAN;
    return std::strtod(s, nullptr);
}

// The JSON without its timing lines, for comparing two runs.
std::string without_timing(const std::string& json) {
    std::stringstream in(json);
    std::string o;
    for (std::string l; std::getline(in, l);)
        if (!contains(l, "\"fps\"")) o += l + "\n";
    return o;
}

const std::string eval_base() {
    return "eval --weights " + quoted(tiny_weights_path()) + " --dataset trek150 --root " + quoted(trek_root());
}

}  // namespace

TEST_CASE("eval writes toolkit-format results and a JSON summary that matches them; --jobs 2 agrees") {
    REQUIRE(exot_test::file_exists(tiny_weights_path()));
    const std::string out1 = scratch.path() + "/out1", json1 = scratch.path() + "/s1.json";
    std::string log;
    int rc = run_exot(eval_base() + " --out " + quoted(out1) + " --threads 1 --json " + quoted(json1), &log);
    INFO(log);
    REQUIRE(rc == 0);
    CHECK(contains(log, "STARK (conf > 0.5)"));
    CHECK(contains(log, "EXOT (ODIN score)"));
    CHECK(contains(log, "TREK-150 toolkit: SS"));
    CHECK(contains(log, "[eval] "));  // the progress line
    CHECK(contains(log,
                   "2 sequences, 24 frames (22 tracked after initialisation: 19 with the target in view, 3 absent)"));

    for (const char* seq : {"seqA", "seqB"}) {
        const std::string s = seq;
        for (const std::string& f :
             {out1 + "/" + s + ".txt", out1 + "/" + s + "_scores.txt", out1 + "/times/" + s + "_time.txt",
              out1 + "/plots/" + s + "_exit.png", out1 + "/plots/" + s + "_success.png"})
            CHECK_MESSAGE(exot_test::file_exists(f), f);
    }
    CHECK(exot_test::file_exists(out1 + "/summary.txt"));
    CHECK(exot_test::file_exists(out1 + "/plots/success.png"));
    CHECK_FALSE(fs::exists(out1 + "/.progress"));

    // The box file: one x,y,w,h line per frame; the first is the initial ground truth.
    {
        std::ifstream f(out1 + "/seqA.txt");
        std::string line;
        int n = 0;
        while (std::getline(f, line)) {
            double v[4];
            CHECK(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3]) == 4);
            if (n == 0) CHECK(line == "20.0000,24.0000,16.0000,16.0000");
            ++n;
        }
        CHECK(n == kFrames);
    }
    // The scores file: a settings header, a column header, then one line per frame.
    {
        const std::string s = read_text(out1 + "/seqB_scores.txt");
        CHECK(contains(s, "# exot eval: odin_epsilon=0.0025 exit_window=20 exit_threshold=0.55 exit_hold=0 odin=1 "
                          "exit_frames_on=1 exit_frames_off=1 hold_threshold=exit_threshold precision=fp32 weights=" + exot::weights_fingerprint(tiny_weights_path()) + " init_frame=0\n"
                          "# conf,score,score_perturbed,score_avg,exit\n"));
    }

    // The JSON: every key, fractions in 0..1, and the same numbers as recomputed here from the
    // files the run wrote.
    const std::string j1 = read_text(json1);
    for (const char* k : {"overall", "sequences", "auc", "op50", "op75", "precision", "norm_precision", "auroc", "fpr",
                          "ss", "nps", "gsr", "tpr_at_phi", "fpr_at_phi", "stark", "success_curve"})
        CHECK_MESSAGE(contains(j1, std::string("\"") + k + "\""), k);
    CHECK(contains(j1, "\"mode\": \"standard\""));
    double auc_sum = 0;
    for (const char* seq : {"seqA", "seqB"}) {
        const size_t at = j1.find(std::string("\"") + seq + "\": {");
        REQUIRE(at != std::string::npos);
        const exot::Sequence s = exot::read_sequence(trek_root() + "/" + seq);
        const exot::SequenceRun r = exot::read_sequence_run(out1, seq, s.size());
        const exot::BoxMetrics m = exot::sequence_box_metrics(r.boxes, s.ground_truth);
        const exot::Trek150Scores t = exot::trek150_scores(r.boxes, s.ground_truth);
        CHECK(json_value(j1, "auc", at) == doctest::Approx(m.auc).epsilon(1e-9));
        CHECK(json_value(j1, "op75", at) == doctest::Approx(m.op75).epsilon(1e-9));
        CHECK(json_value(j1, "norm_precision", at) == doctest::Approx(m.norm_precision20).epsilon(1e-9));
        CHECK(json_value(j1, "gsr", at) == doctest::Approx(t.gsr).epsilon(1e-9));
        for (const char* k : {"auc", "op50", "op75", "precision", "norm_precision", "ss", "nps", "gsr"}) {
            const double v = json_value(j1, k, at);
            CHECK_MESSAGE((v >= 0 && v <= 1), k);
        }
        auc_sum += m.auc;
    }
    const size_t overall = j1.find("\"overall\": {");
    CHECK(json_value(j1, "auc", overall) == doctest::Approx(auc_sum / 2).epsilon(1e-9));
    CHECK(json_value(j1, "exit_sequences", overall) == 1);
    // Only seqB has absent frames, so the exit metrics are its own.
    const size_t at_b = j1.find("\"seqB\": {");
    CHECK(std::isfinite(json_value(j1, "auroc", at_b)));
    CHECK(json_value(j1, "auroc", overall) == doctest::Approx(json_value(j1, "auroc", at_b)).epsilon(1e-9));
    CHECK(std::isnan(json_value(j1, "auroc", j1.find("\"seqA\": {"))));

    // Two child processes writing into another folder: the same files and the same summary.
    const std::string out2 = scratch.path() + "/out2", json2 = scratch.path() + "/s2.json";
    rc = run_exot(eval_base() + " --out " + quoted(out2) + " --jobs 2 --threads 2 --json " + quoted(json2), &log);
    REQUIRE(rc == 0);
    CHECK(contains(log, "(2 jobs)"));
    const std::string j2 = read_text(json2);
    CHECK(without_timing(j1) == without_timing(j2));
    for (const char* f : {"seqA.txt", "seqB.txt", "seqA_scores.txt", "seqB_scores.txt"})
        CHECK_MESSAGE(read_text(out1 + "/" + f) == read_text(out2 + "/" + f), f);
    CHECK(read_text(out1 + "/summary.txt").substr(0, 200) == read_text(out2 + "/summary.txt").substr(0, 200));

    // --resume keeps complete results (no tracking) and re-runs a sequence whose files are partial.
    std::ofstream(out2 + "/seqB_scores.txt", std::ios::trunc) << "# truncated\n0.5,0,0,0,0\n";
    const std::string json3 = scratch.path() + "/s3.json";
    rc = run_exot(eval_base() + " --out " + quoted(out2) + " --threads 1 --resume --no-plots --json " + quoted(json3),
                  &log);
    REQUIRE(rc == 0);
    CHECK(contains(log, "tracked 1 sequences"));
    CHECK(contains(log, "1 reused (--resume)"));
    CHECK(without_timing(j1) == without_timing(read_text(json3)));
}

TEST_CASE("eval --upstream-compatible counts absent frames as P_norm hits; --sequences selects") {
    const std::string out = scratch.path() + "/out_up", json = scratch.path() + "/up.json";
    std::string log;
    const int rc = run_exot(eval_base() + " --out " + quoted(out) +
                                " --threads 1 --sequences seqB --no-plots --upstream-compatible"
                                " --json " +
                                quoted(json),
                            &log);
    REQUIRE(rc == 0);
    CHECK(contains(log, "upstream-compatible computations"));
    CHECK_FALSE(fs::exists(out + "/seqA.txt"));
    CHECK_FALSE(fs::exists(out + "/plots"));
    const std::string j = read_text(json);
    CHECK(contains(j, "\"mode\": \"upstream-compatible\""));
    const exot::Sequence s = exot::read_sequence(trek_root() + "/seqB");
    const exot::SequenceRun r = exot::read_sequence_run(out, "seqB", s.size());
    const exot::BoxMetrics up = exot::sequence_box_metrics(r.boxes, s.ground_truth, exot::BoxMetricsMode::Upstream);
    const size_t at = j.find("\"seqB\": {");
    CHECK(json_value(j, "norm_precision", at) == doctest::Approx(up.norm_precision20).epsilon(1e-9));
    // 3 absent frames over 9 visible ones: at least 1/3 above 0 whatever the boxes.
    CHECK(up.norm_precision20 >= 3.0 / 9.0);
    CHECK(up.precision[0] >= 3.0 / 9.0);
}

TEST_CASE("eval --dataset rmot evaluates the auto and human splits") {
    const std::string out = scratch.path() + "/out_rmot", json = scratch.path() + "/rmot.json";
    std::string log;
    int rc =
        run_exot("eval --weights " + quoted(tiny_weights_path()) + " --dataset rmot --root " + quoted(rmot_root()) +
                     " --out " + quoted(out) + " --threads 1 --no-plots --json " + quoted(json),
                 &log);
    REQUIRE(rc == 0);
    CHECK(contains(log, "[auto] 1 sequences"));
    CHECK(contains(log, "[human] 1 sequences"));
    CHECK(contains(log, "all splits together:"));
    CHECK(exot_test::file_exists(out + "/auto/robot1.txt"));
    CHECK(exot_test::file_exists(out + "/human/person1_scores.txt"));
    const std::string j = read_text(json);
    CHECK(contains(j, "\"splits\": {"));
    CHECK(contains(j, "\"auto\": {"));
    CHECK(contains(j, "\"human\": {"));
    CHECK(json_value(j, "sequences", j.find("\"overall\": {")) == 2);
    CHECK(contains(j, "\"auto/robot1\": {"));  // the combined list names the split
    // robot1's ground truth has no line for frame 0, which gets the first line's box (frame 1's,
    // (23, 25)) as upstream's loader does; the tracker starts from it.
    CHECK(read_text(out + "/auto/robot1.txt").substr(0, 32) == "23.0000,25.0000,16.0000,16.0000\n");

    // One split alone, by its folder.
    rc = run_exot("eval --weights " + quoted(tiny_weights_path()) + " --dataset rmot --root " +
                      quoted(rmot_root() + "/auto") + " --out " + quoted(out + "/only") + " --threads 1 --no-plots",
                  &log);
    REQUIRE(rc == 0);
    CHECK(exot_test::file_exists(out + "/only/robot1.txt"));
    CHECK(read_text(out + "/only/robot1.txt") == read_text(out + "/auto/robot1.txt"));
}

// (Each start of the binary costs about a second on a loaded machine, so only a few.)
TEST_CASE("eval rejects bad usage with exit code 2") {
    std::string out;
    const std::string w = " --weights " + quoted(tiny_weights_path()), o = " --out " + quoted(scratch.path() + "/bad");
    const std::string ok = "eval" + w + " --dataset trek150 --root " + quoted(trek_root()) + o;
    CHECK(run_exot("eval", &out) == 2);
    CHECK(run_exot("eval --dataset trek150 --root " + quoted(trek_root()) + o, &out) == 2);
    CHECK(contains(out, "--weights is required"));
    CHECK(run_exot("eval" + w + " --dataset otb --root " + quoted(trek_root()) + o, &out) == 2);
    CHECK(contains(out, "unknown dataset 'otb'"));
    CHECK(run_exot("eval" + w + " --dataset trek150" + o, &out) == 2);
    CHECK(run_exot(ok + " --jobs 0", &out) == 2);
    CHECK(run_exot(ok + " --sequences nosuch", &out) == 2);
    CHECK(contains(out, "no sequence named 'nosuch'"));
    CHECK(run_exot(ok + " --bogus", &out) == 2);
    CHECK(run_exot("eval" + w + " --dataset trek150 --root " + quoted(scratch.path() + "/missing") + o, &out) == 1);
    CHECK(contains(out, "folder not found"));
    CHECK(run_exot("eval --help", &out) == 0);
    CHECK(contains(out, "--upstream-compatible"));
}
