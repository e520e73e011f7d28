// `exot calibrate` end to end on a generated sequence with the tiny model: it runs, writes
// the options file, `exot track --config` applies it (flags still override), and the chosen
// phi keeps exactly ceil(95%) of the visible frames in view. Bad usage exits with 2.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/cli_runner.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/stb_write.h"
#include "tests/support/synthetic_frames.h"
#include "tests/support/test_support.h"
#include "tracker/io/options_file.h"

namespace fs = std::filesystem;

namespace {

using namespace exot_test;

constexpr int kFrames = 44, kW = 160, kH = 120, kSide = 24;
bool visible_frame(int i) { return i < 30 || i >= 36; }  // frames 30..35: the object is out of view
int object_x(int i) { return 20 + 2 * i; }
int object_y(int i) { return 40 + (i % 7); }

const ScratchDir scratch("calibrate_cli");

// A textured square on a noisy gradient; the ground truth marks absent frames three ways.
std::string make_sequence() {
    const std::string dir = scratch.path() + "/seq";
    if (fs::exists(dir + "/groundtruth.txt")) return dir;
    fs::create_directories(dir);
    std::ofstream gt(dir + "/groundtruth.txt");
    uint32_t rng = 12345;
    std::vector<uint8_t> px(size_t(kW) * kH * 3);
    for (int i = 0; i < kFrames; ++i) {
        draw_noisy_gradient(px, kW, kH, 4, 3, &rng);
        if (visible_frame(i)) {
            draw_checker_square(px, kW, object_x(i), object_y(i), kSide, 6);
            gt << object_x(i) << "," << object_y(i) << "," << kSide << "," << kSide << "\n";
        } else {
            gt << (i % 3 == 0 ? "-1,-1,-1,-1" : i % 3 == 1 ? "0,0,0,0" : "nan,nan,nan,nan") << "\n";
        }
        char name[64];
        std::snprintf(name, sizeof name, "/frame_%04d.png", i);
        REQUIRE(stbi_write_png((dir + name).c_str(), kW, kH, 3, px.data(), kW * 3) != 0);
    }
    return dir;
}

// The `exit` column of results.tsv, row per frame.
std::vector<int> exit_column(const std::string& path) {
    std::ifstream f(path);
    std::string line;
    std::getline(f, line);
    std::vector<int> ex;
    while (std::getline(f, line)) {
        std::istringstream ss(line);
        std::string cell;
        for (int c = 0; c < 10; ++c) std::getline(ss, cell, '\t');  // column 10 = exit
        ex.push_back(std::stoi(cell));
    }
    return ex;
}

}  // namespace

TEST_CASE("calibrate writes the options file and track --config applies it") {
    REQUIRE(exot_test::file_exists(tiny_weights_path()));
    const std::string seq = make_sequence(), cfg = scratch.path() + "/options.txt";
    std::string out;
    int rc = run_exot("calibrate --weights " + quoted(tiny_weights_path()) + " --data " + quoted(seq) +
                          " --epsilons 0.01,0.02 --exit-window 5 --threads 1 --out " + quoted(cfg),
                      &out);
    INFO(out);
    REQUIRE(rc == 0);
    CHECK(contains(out, "on 1 sequences: 43 frames tracked after initialisation, 37 visible, 6 absent"));
    CHECK(contains(out, "epsilon* = "));
    CHECK(contains(out, "AUROC"));
    CHECK(contains(out, "neg_threshold"));
    REQUIRE(exot_test::file_exists(cfg));

    exot::TrackerOptions o;
    exot::read_options_file(cfg, o);
    CHECK((o.epsilon == 0.01 || o.epsilon == 0.02));
    CHECK(o.exit_window == 5);
    REQUIRE(std::isfinite(o.exit_threshold));
    // The tracker settings it ran with: the file's exit_hold (the tiny model's: off), recorded.
    CHECK(contains(out, "tracker settings: exit_hold 0 (the weights file's)"));
    CHECK(o.exit_hold == 0);
    CHECK(std::isnan(o.hold_threshold));

    // track picks every value up ...
    const std::string res = scratch.path() + "/results.tsv";
    const std::string track = "track --weights " + quoted(tiny_weights_path()) + " --frames " + quoted(seq) +
                              " --init " + std::to_string(object_x(0)) + "," + std::to_string(object_y(0)) +
                              ",24,24 --threads 1 --quiet --out " + quoted(res) + " --config " + quoted(cfg);
    rc = run_exot(track, &out);
    REQUIRE(rc == 0);
    char expect[160];
    std::snprintf(expect, sizeof expect, "exit decision: epsilon %g, moving average over 5 frames, exit below %g",
                  o.epsilon, o.exit_threshold);
    CHECK(contains(out, expect));
    // ... and phi splits the visible frames as calibrated: ceil(0.95 * 37) = 36 of the 37
    // visible frames after the first keep a moving average >= phi (exactly, without ties).
    const std::vector<int> ex = exit_column(res);
    REQUIRE(ex.size() == size_t(kFrames));
    int visible = 0, kept = 0;
    for (int i = 1; i < kFrames; ++i)
        if (visible_frame(i)) ++visible, kept += ex[size_t(i)] == 0;
    CHECK(visible == 37);
    CHECK(kept == 36);

    // Command-line flags override the file.
    rc = run_exot(track + " --exit-threshold 0.5 --exit-window 3 --epsilon 0.04", &out);
    REQUIRE(rc == 0);
    CHECK(contains(out, "exit decision: epsilon 0.04, moving average over 3 frames, exit below 0.5"));
}

TEST_CASE("calibrate with the hold: phi is placed on the frames track --config then follows") {
    const std::string seq = make_sequence(), cfg = scratch.path() + "/options_hold.txt";
    std::string out;
    // --rounds 0: the hold stays at the file's threshold (round 0 of the fixed-point search).
    int rc = run_exot("calibrate --weights " + quoted(tiny_weights_path()) + " --data " + quoted(seq) +
                          " --epsilons 0.02 --exit-window 5 --exit-hold 1 --rounds 0 --threads 1 --out " + quoted(cfg),
                      &out);
    INFO(out);
    REQUIRE(rc == 0);
    CHECK(contains(out, "tracker settings: exit_hold 1 (--exit-hold)"));
    exot::TrackerOptions o;
    exot::read_options_file(cfg, o);
    CHECK(o.exit_hold == 1);
    REQUIRE(std::isfinite(o.hold_threshold));
    CHECK(o.hold_threshold == exot::ExotWeights::load(tiny_weights_path())->cfg.exit_threshold);
    // The boxes with the options file are those of the hold at the file's threshold, which
    // calibrate tracked: phi changes the exit flag only.
    const std::string base = "track --weights " + quoted(tiny_weights_path()) + " --frames " + quoted(seq) + " --init " +
                             std::to_string(object_x(0)) + "," + std::to_string(object_y(0)) +
                             ",24,24 --threads 1 --quiet --epsilon 0.02 --exit-window 5 --out ";
    const std::string a = scratch.path() + "/hold_cfg.tsv", b = scratch.path() + "/hold_file.tsv";
    REQUIRE(run_exot(base + quoted(a) + " --config " + quoted(cfg), &out) == 0);
    REQUIRE(run_exot(base + quoted(b) + " --exit-hold 1", &out) == 0);
    auto boxes = [](const std::string& path) {
        std::ifstream f(path);
        std::vector<std::string> rows;
        for (std::string l; std::getline(f, l);) {
            std::istringstream ss(l);
            std::string c, row;
            for (int k = 0; k < 5 && std::getline(ss, c, '\t'); ++k) row += c + " ";
            rows.push_back(row);
        }
        return rows;
    };
    CHECK(boxes(a) == boxes(b));
    CHECK(boxes(a).size() == size_t(kFrames) + 1);
}

TEST_CASE("calibrate's fixed-point rounds with the hold and hysteresis: track --config keeps the promised TPR") {
    const std::string seq = make_sequence(), cfg = scratch.path() + "/options_rounds.txt";
    std::string out;
    int rc = run_exot("calibrate --weights " + quoted(tiny_weights_path()) + " --data " + quoted(seq) +
                          " --epsilons 0.02 --exit-window 3 --exit-hold 1 --exit-frames-on 2 --exit-frames-off 2"
                          " --rounds 3 --threads 1 --out " + quoted(cfg),
                      &out);
    INFO(out);
    REQUIRE(rc == 0);
    CHECK(contains(out, "exot calibrate: round 0/3: hold at "));
    CHECK(contains(out, "keeping round "));
    CHECK(contains(out, "exit frames on/off 2/2"));
    exot::TrackerOptions o;
    exot::read_options_file(cfg, o);
    CHECK(o.exit_hold == 1);
    CHECK(o.exit_frames_on == 2);
    CHECK(o.exit_frames_off == 2);
    REQUIRE(std::isfinite(o.hold_threshold));
    REQUIRE(std::isfinite(o.exit_threshold));
    // The flag track raises with the file (hysteresis and hold included) keeps >= 95% of the 37
    // visible frames after the first one present: ceil(0.95 * 37) = 36.
    const std::string res = scratch.path() + "/rounds.tsv";
    const std::string base = "track --weights " + quoted(tiny_weights_path()) + " --frames " + quoted(seq) + " --init " +
                             std::to_string(object_x(0)) + "," + std::to_string(object_y(0)) +
                             ",24,24 --threads 1 --quiet --config " + quoted(cfg) + " --out ";
    REQUIRE(run_exot(base + quoted(res), &out) == 0);
    const std::vector<int> ex = exit_column(res);
    REQUIRE(ex.size() == size_t(kFrames));
    int visible = 0, kept = 0;
    for (int i = 1; i < kFrames; ++i)
        if (visible_frame(i)) ++visible, kept += ex[size_t(i)] == 0;
    CHECK(visible == 37);
    CHECK(kept >= 36);
    // The file's own promise line names the pooled TPR of those frames.
    char promise[64];
    std::snprintf(promise, sizeof promise, "pooled over frames: TPR %.4f", kept / 37.0);
    CHECK(contains(read_text(cfg), promise));
}

TEST_CASE("calibrate --halve halves the best epsilon; --data repeats") {
    const std::string seq = make_sequence(), cfg = scratch.path() + "/halved.txt";
    std::string out;
    const int rc = run_exot("calibrate --weights " + quoted(tiny_weights_path()) + " --data " + quoted(seq) +
                                " --data " + quoted(seq) + " --epsilons 0.02 --halve --threads 1 --out " + quoted(cfg),
                            &out);
    REQUIRE(rc == 0);
    CHECK(contains(out, "on 2 sequences"));
    CHECK(contains(out, "epsilon* = 0.01 (best 0.02, halved"));
    exot::TrackerOptions o;
    exot::read_options_file(cfg, o);
    CHECK(o.epsilon == 0.01);
    CHECK(o.exit_window == 20);  // the tiny model's default window
}

TEST_CASE("calibrate and track --config reject bad input") {
    const std::string seq = make_sequence();
    std::string out;
    const std::string w = " --weights " + quoted(tiny_weights_path());
    CHECK(run_exot("calibrate" + w, &out) == 2);
    CHECK(contains(out, "--data DIR is required"));
    CHECK(run_exot("calibrate --data " + quoted(seq), &out) == 2);
    CHECK(contains(out, "--weights is required"));
    CHECK(run_exot("calibrate" + w + " --data " + quoted(seq) + " --epsilons 0.01,abc", &out) == 2);
    CHECK(contains(out, "--epsilons must be a finite number, got 'abc'"));
    CHECK(run_exot("calibrate" + w + " --data " + quoted(seq) + " --epsilons ''", &out) == 2);
    CHECK(run_exot("calibrate" + w + " --data " + quoted(seq) + " --epsilons 0.01,", &out) == 2);
    CHECK(run_exot("calibrate" + w + " --data " + quoted(seq) + " --epsilons=-0.01", &out) == 2);
    CHECK(contains(out, "must be >= 0"));
    CHECK(run_exot("calibrate" + w + " --data " + quoted(seq) + " --bogus 1", &out) == 2);
    CHECK(run_exot("calibrate" + w + " --data " + quoted(seq) + " --threads 0", &out) == 2);
    CHECK(run_exot("calibrate" + w + " --data " + quoted(scratch.path() + "/missing"), &out) == 1);
    CHECK(contains(out, "folder not found"));
    CHECK(run_exot("calibrate --help", &out) == 0);
    CHECK(contains(out, "--halve"));
    CHECK_FALSE(contains(out, "convert"));  // a robot PC has no Python converter to rerun
    CHECK(contains(out, "hold_threshold"));
    CHECK(contains(out, "--rounds N"));
    CHECK(run_exot("calibrate" + w + " --data " + quoted(seq) + " --rounds -1", &out) == 2);
    CHECK(run_exot("calibrate" + w + " --data " + quoted(seq) + " --exit-frames-on 0", &out) == 2);

    const std::string track = "track" + w + " --frames " + quoted(seq) + " --init 20,40,24,24 --quiet --out " +
                              quoted(scratch.path() + "/r.tsv");
    CHECK(run_exot(track + " --config " + quoted(scratch.path() + "/none.txt"), &out) == 1);
    CHECK(contains(out, "cannot open the options file"));
    const std::string bad = scratch.path() + "/bad_options.txt";
    std::ofstream(bad) << "odin_epsilon = 0.01\nthreshold = 3\n";
    CHECK(run_exot(track + " --config " + quoted(bad), &out) == 1);
    CHECK(contains(out, ":2: unknown key 'threshold'"));
}
