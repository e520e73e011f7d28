// `exot eval` past one process: --shard K/N and --merge against a single run (the merged
// summary byte-identical when the same files are merged, equal but for the measured speed
// when the shards tracked them), the merge's refusals (a missing sequence, a sequence twice
// with different settings, sequences made with different settings or weights), --resume
// recomputing results whose fingerprint differs, and --sweep. With the tiny model on a
// generated TREK-150-style root of four sequences: seqA always in view, seqB with three
// absent frames, seqC longer, seqD with the target absent in every frame.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/cli_runner.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/stb_write.h"
#include "tests/support/synthetic_frames.h"
#include "tests/support/test_support.h"
#include "tracker/eval/run_fingerprint.h"

namespace fs = std::filesystem;

namespace {

using namespace exot_test;

constexpr int kW = 96, kH = 72, kSide = 16;

const ScratchDir scratch("eval_shards_cli");

void make_sequence(const std::string& dir, uint32_t seed, int frames, bool (*visible)(int)) {
    fs::create_directories(dir + "/img");
    std::ofstream gt(dir + "/groundtruth_rect.txt");
    uint32_t rng = seed;
    std::vector<uint8_t> px(size_t(kW) * kH * 3);
    for (int i = 0; i < frames; ++i) {
        draw_noisy_gradient(px, kW, kH, 2, 1, &rng);
        const int x = 20 + 2 * i % 50, y = 24 + (i % 4);
        if (visible(i)) {
            draw_checker_square(px, kW, x, y, kSide, 4);
            gt << x << "," << y << "," << kSide << "," << kSide << "\n";
        } else {
            gt << "-1,-1,-1,-1\n";
        }
        char name[64];
        std::snprintf(name, sizeof name, "/img/%08d.png", i + 1);
        REQUIRE(stbi_write_png((dir + name).c_str(), kW, kH, 3, px.data(), kW * 3) != 0);
    }
}

bool always(int) { return true; }
bool never(int) { return false; }
bool gap(int i) { return i < 5 || i > 7; }

const char* kSequences[] = {"seqA", "seqB", "seqC", "seqD"};

std::string root() {
    const std::string r = scratch.path() + "/trek";
    if (!fs::exists(r)) {
        make_sequence(r + "/seqA", 11, 10, always);
        make_sequence(r + "/seqB", 22, 12, gap);
        make_sequence(r + "/seqC", 33, 20, gap);
        make_sequence(r + "/seqD", 44, 6, never);
    }
    return r;
}

std::string slurp(const std::string& path) {
    std::ifstream f(path);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

// Text without the lines holding `word` (the measured speed, which no two runs share).
std::string without(const std::string& text, const std::string& word) {
    std::stringstream in(text);
    std::string o;
    for (std::string l; std::getline(in, l);)
        if (!contains(l, word)) o += l + "\n";
    return o;
}

std::string eval_args() {
    return "eval --weights " + quoted(tiny_weights_path()) + " --dataset trek150 --root " + quoted(root()) +
           " --threads 1 --no-plots";
}
std::string merge_args(const std::string& out) {
    return "eval --merge " + quoted(out) + " --dataset trek150 --root " + quoted(root()) + " --no-plots";
}

// A single run over all four sequences, made once.
std::string single_run() {
    const std::string out = scratch.path() + "/single";
    if (!fs::exists(out + "/summary.txt")) {
        std::string log;
        const int rc = run_exot(eval_args() + " --out " + quoted(out) + " --json " + quoted(out + ".json"), &log);
        INFO(log);
        REQUIRE(rc == 0);
    }
    return out;
}

// Copies one sequence's three result files from one result folder to another.
void copy_result(const std::string& from, const std::string& to, const std::string& seq) {
    fs::create_directories(to + "/times");
    for (const std::string& f : {seq + ".txt", seq + "_scores.txt", "times/" + seq + "_time.txt"})
        fs::copy_file(from + "/" + f, to + "/" + f, fs::copy_options::overwrite_existing);
}

}  // namespace

TEST_CASE("three shards and --merge give the single run's results and summary") {
    REQUIRE(file_exists(tiny_weights_path()));
    const std::string single = single_run(), out = scratch.fresh("sharded");
    std::set<std::string> seen;
    for (int k = 0; k < 3; ++k) {
        std::string log;
        const int rc = run_exot(eval_args() + " --out " + quoted(out) + " --shard " + std::to_string(k) + "/3", &log);
        INFO(log);
        REQUIRE(rc == 0);
        CHECK(contains(log, "shard " + std::to_string(k) + "/3: tracked"));
        CHECK(contains(log, "the report: exot eval --merge"));
        CHECK_FALSE(fs::exists(out + "/summary.txt"));  // only the merge writes it
        for (const char* s : kSequences)
            if (fs::exists(out + "/" + s + "_scores.txt")) seen.insert(s);
    }
    CHECK(seen.size() == 4);
    // Balanced by frames (20, 12, 10, 6): seqC alone, seqB, seqA + seqD.
    for (const char* s : kSequences) CHECK_MESSAGE(slurp(single + "/" + s + "_scores.txt") ==
                                                       slurp(out + "/" + s + "_scores.txt"), s);
    std::string log;
    REQUIRE(run_exot(merge_args(out) + " --json " + quoted(out + ".json"), &log) == 0);
    CHECK(contains(log, "merged 4 sequences made with odin_epsilon=0.0025"));
    CHECK(without(slurp(single + "/summary.txt"), "speed:") == without(slurp(out + "/summary.txt"), "speed:"));
    CHECK(without(slurp(single + ".json"), "\"fps\"") == without(slurp(out + ".json"), "\"fps\""));
}

TEST_CASE("the shard of each sequence depends only on names and lengths") {
    const std::string out1 = scratch.fresh("parts1"), out2 = scratch.fresh("parts2");
    std::string log;
    // The same part twice, with the names selected in another order.
    REQUIRE(run_exot(eval_args() + " --out " + quoted(out1) + " --shard 2/3 --sequences seqA,seqB,seqC,seqD", &log) ==
            0);
    REQUIRE(run_exot(eval_args() + " --out " + quoted(out2) + " --shard 2/3 --sequences seqD,seqC,seqB,seqA", &log) ==
            0);
    for (const char* s : kSequences)
        CHECK_MESSAGE(fs::exists(out1 + "/" + s + "_scores.txt") == fs::exists(out2 + "/" + s + "_scores.txt"), s);
    // Longest first onto the least loaded: seqC (20) -> 0, seqB (12) -> 1, seqA (10) -> 2, seqD (6) -> 2.
    CHECK(fs::exists(out1 + "/seqA_scores.txt"));
    CHECK(fs::exists(out1 + "/seqD_scores.txt"));
    CHECK_FALSE(fs::exists(out1 + "/seqB_scores.txt"));
    CHECK_FALSE(fs::exists(out1 + "/seqC_scores.txt"));
    // More shards than sequences: the extra shards have nothing to do.
    REQUIRE(run_exot(eval_args() + " --out " + quoted(out1) + " --shard 6/7", &log) == 0);
    CHECK(contains(log, "shard 6/7: tracked 0 sequences"));
}

TEST_CASE("--merge of one run's files spread over folders is byte-identical to that run's summary") {
    const std::string single = single_run(), x = scratch.fresh("spread_x"), y = scratch.fresh("spread_y"),
                      out = scratch.fresh("spread_out");
    copy_result(single, x, "seqA");
    copy_result(single, x, "seqC");
    copy_result(single, y, "seqB");
    copy_result(single, y, "seqD");
    copy_result(single, out, "seqD");  // also in OUT: the same fingerprint, so allowed
    std::string log;
    REQUIRE(run_exot(merge_args(out) + " " + quoted(x) + " " + quoted(y), &log) == 0);
    CHECK(slurp(out + "/summary.txt") == slurp(single + "/summary.txt"));
    for (const char* s : kSequences) CHECK(file_exists(out + "/" + s + "_scores.txt"));  // copied into OUT
}

TEST_CASE("--merge refuses missing sequences and results made with other settings or weights") {
    const std::string single = single_run();
    std::string log;
    // seqB missing.
    const std::string partial = scratch.fresh("partial");
    for (const char* s : {"seqA", "seqC", "seqD"}) copy_result(single, partial, s);
    CHECK(run_exot(merge_args(partial), &log) == 1);
    CHECK(contains(log, "1 sequence has no complete results"));
    CHECK(contains(log, "seqB"));
    CHECK_FALSE(fs::exists(partial + "/summary.txt"));
    // A result cut short counts as missing.
    copy_result(single, partial, "seqB");
    {
        std::string s = slurp(partial + "/seqB_scores.txt");
        write_text(partial + "/seqB_scores.txt", s.substr(0, s.size() / 2));
    }
    CHECK(run_exot(merge_args(partial), &log) == 1);
    CHECK(contains(log, "seqB"));

    // seqB once more, tracked with another exit threshold, in another folder.
    const std::string other = scratch.fresh("other");
    REQUIRE(run_exot(eval_args() + " --out " + quoted(other) + " --sequences seqB --exit-threshold 0.7", &log) == 0);
    copy_result(single, partial, "seqB");
    CHECK(run_exot(merge_args(partial) + " " + quoted(other), &log) == 1);
    CHECK(contains(log, "sequence seqB is in"));
    CHECK(contains(log, "with different settings (exit_threshold 0.55 -> 0.7)"));
    // Sequences made with different settings.
    const std::string mixed = scratch.fresh("mixed");
    for (const char* s : {"seqA", "seqC", "seqD"}) copy_result(single, mixed, s);
    copy_result(other, mixed, "seqB");
    CHECK(run_exot(merge_args(mixed), &log) == 1);
    CHECK(contains(log, "were made with different weights or settings (exit_threshold"));
    // Checked against the weights and settings given.
    copy_result(single, mixed, "seqB");
    CHECK(run_exot(merge_args(mixed) + " --weights " + quoted(tiny_weights_path()) + " --exit-threshold 0.7", &log) ==
          1);
    CHECK(contains(log, "other weights or settings than the ones given (exit_threshold 0.55 -> 0.7)"));
    const std::string demo_model = std::string(EXOT_SOURCE_DIR) + "/models/exot-s.exot";
    CHECK(run_exot(merge_args(mixed) + " --weights " + quoted(demo_model), &log) == 1);
    CHECK(contains(log, "(weights " + exot::weights_fingerprint(tiny_weights_path()) + " -> " +
                            exot::weights_fingerprint(demo_model)));
    REQUIRE(run_exot(merge_args(mixed) + " --weights " + quoted(tiny_weights_path()), &log) == 0);

    // Usage.
    CHECK(run_exot(merge_args(mixed) + " --resume", &log) == 2);
    CHECK(run_exot(merge_args(mixed) + " --exit-threshold 0.7", &log) == 2);
    CHECK(contains(log, "only together with --weights"));
    CHECK(run_exot(eval_args() + " --out " + quoted(mixed) + " --shard 3/3", &log) == 2);
    CHECK(contains(log, "K counts from 0"));
    CHECK(run_exot(eval_args() + " --out " + quoted(mixed) + " --shard 1", &log) == 2);
    CHECK(run_exot(merge_args(scratch.path() + "/nosuch"), &log) == 1);
    CHECK(contains(log, "folder not found"));
}

TEST_CASE("--resume recomputes results made with other settings or weights, and says so") {
    const std::string out = scratch.fresh("resume"), fresh = scratch.fresh("resume_fresh");
    std::string log;
    const std::string sel = " --sequences seqB,seqC";
    REQUIRE(run_exot(eval_args() + sel + " --out " + quoted(out), &log) == 0);
    // The same settings: everything kept.
    REQUIRE(run_exot(eval_args() + sel + " --out " + quoted(out) + " --resume", &log) == 0);
    CHECK(contains(log, "tracked 0 sequences"));
    CHECK(contains(log, "2 reused (--resume)"));
    // Other settings: both tracked again, named on stderr, and the figures are those of a fresh run.
    const std::string changed = " --exit-threshold 5 --epsilon 0";
    REQUIRE(run_exot(eval_args() + sel + changed + " --out " + quoted(out) + " --resume --json " +
                         quoted(out + ".json"),
                     &log) == 0);
    CHECK(contains(log, "--resume: seqB: odin_epsilon 0.0025 -> 0, exit_threshold 0.55 -> 5"));
    CHECK(contains(log, "tracking it again"));
    CHECK(contains(log, "tracked 2 sequences"));
    REQUIRE(run_exot(eval_args() + sel + changed + " --out " + quoted(fresh) + " --json " + quoted(fresh + ".json"),
                     &log) == 0);
    CHECK(without(slurp(out + ".json"), "\"fps\"") == without(slurp(fresh + ".json"), "\"fps\""));
    CHECK(slurp(out + "/seqB_scores.txt") == slurp(fresh + "/seqB_scores.txt"));
    // Other weights: tracked again.
    const std::string demo_model = std::string(EXOT_SOURCE_DIR) + "/models/exot-s.exot";
    REQUIRE(run_exot("eval --weights " + quoted(demo_model) + " --dataset trek150 --root " + quoted(root()) +
                         " --threads 1 --no-plots --sequences seqB --out " + quoted(out) + " --resume",
                     &log) == 0);
    CHECK(contains(log, "seqB: weights " + exot::weights_fingerprint(tiny_weights_path()) + " -> "));
    CHECK(contains(log, "tracked 1 sequences"));
    // A result without a fingerprint (an older file) is tracked again too.
    std::string s = slurp(fresh + "/seqB_scores.txt");
    s = "# exot eval: odin_epsilon=0 exit_window=20 exit_threshold=5 init_frame=0" + s.substr(s.find('\n'));
    write_text(fresh + "/seqB_scores.txt", s);
    REQUIRE(run_exot(eval_args() + " --sequences seqB" + changed + " --out " + quoted(fresh) + " --resume", &log) == 0);
    CHECK(contains(log, "seqB: no fingerprint recorded"));
    CHECK(contains(log, "tracked 1 sequences"));
}

TEST_CASE("--sweep writes one evaluation per setting and a table across them") {
    const std::string out = scratch.fresh("sweep");
    std::string log;
    REQUIRE(run_exot(eval_args() + " --sequences seqB --out " + quoted(out) +
                         " --sweep exit_threshold=0.5,0.6 --sweep exit-window=1,3 --json " + quoted(out + ".json"),
                     &log) == 0);
    const char* settings[] = {"exit_threshold=0.5,exit_window=1", "exit_threshold=0.5,exit_window=3",
                              "exit_threshold=0.6,exit_window=1", "exit_threshold=0.6,exit_window=3"};
    const std::string table = slurp(out + "/sweep.txt");
    CHECK(contains(table, "sweep over 4 settings"));
    for (const char* s : settings) {
        CHECK_MESSAGE(file_exists(out + "/" + s + "/summary.txt"), s);
        CHECK_MESSAGE(contains(table, std::string(s) + " "), s);
        CHECK(contains(slurp(out + ".json"), "\"" + std::string(s) + "\": {"));
    }
    CHECK(contains(slurp(out + "/exit_threshold=0.6,exit_window=3/seqB_scores.txt"),
                   "exit_window=3 exit_threshold=0.6 exit_hold=0"));
    // One setting's row equals an evaluation with those options alone.
    const std::string alone = scratch.fresh("sweep_alone");
    REQUIRE(run_exot(eval_args() + " --sequences seqB --out " + quoted(alone) + " --exit-threshold 0.6 --exit-window 3",
                     &log) == 0);
    CHECK(without(slurp(alone + "/summary.txt"), "speed:") ==
          without(slurp(out + "/exit_threshold=0.6,exit_window=3/summary.txt"), "speed:"));
    CHECK(run_exot(eval_args() + " --out " + quoted(out) + " --sweep phi=1,2", &log) == 2);
    CHECK(contains(log, "unknown setting 'phi'"));
    CHECK(run_exot(eval_args() + " --out " + quoted(out) + " --sweep exit_window=0.5", &log) == 2);
}

TEST_CASE("a sequence with every frame absent and one without absent frames are reported, not fatal") {
    const std::string single = single_run();
    const std::string s = slurp(single + "/summary.txt");
    // seqD: never tracked (no visible box to start from): its box and exit metrics are n/a and
    // it is left out of the averages; seqA has no absent frame: its exit metrics are n/a.
    CHECK(contains(s, "4 sequences, 48 frames"));
    CHECK(contains(s, "exit metrics averaged over the 2 sequences with absent frames"));
    std::stringstream in(s);
    for (std::string l; std::getline(in, l);) {
        if (l.rfind("seqD ", 0) == 0) CHECK_MESSAGE(contains(l, "n/a"), l);
        if (l.rfind("seqA ", 0) == 0) CHECK_MESSAGE(contains(l, "n/a"), l);
    }
    const std::string d = slurp(single + "/seqD_scores.txt");
    CHECK(contains(d, "init_frame=6"));
}
