// `exot calibrate` end to end on a generated sequence with the tiny model: it runs, writes
// the options file, `exot track --config` applies it (flags still override), and the chosen
// phi keeps exactly ceil(95%) of the visible frames in view. Bad usage exits with 2.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

// stb's own code trips the project's warning flags; they stay on for everything else.
#define STB_IMAGE_WRITE_IMPLEMENTATION
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <stb_image_write.h>
#pragma GCC diagnostic pop
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/test_support.h"
#include "tracker/io/options_file.h"

namespace fs = std::filesystem;

namespace {

constexpr int kFrames = 44, kW = 160, kH = 120, kSide = 24;
bool visible_frame(int i) { return i < 30 || i >= 36; }  // frames 30..35: the object is out of view
int object_x(int i) { return 20 + 2 * i; }
int object_y(int i) { return 40 + (i % 7); }

std::string work_dir() { return exot_test::testdata_dir() + "/calibrate_cli_" + std::to_string(::getpid()); }

struct Cleanup {
    ~Cleanup() { fs::remove_all(work_dir()); }
} cleanup;

// A textured square on a noisy gradient; the ground truth marks absent frames three ways.
std::string make_sequence() {
    const std::string dir = work_dir() + "/seq";
    if (fs::exists(dir + "/groundtruth.txt")) return dir;
    fs::create_directories(dir);
    std::ofstream gt(dir + "/groundtruth.txt");
    uint32_t rng = 12345;
    std::vector<uint8_t> px(size_t(kW) * kH * 3);
    for (int i = 0; i < kFrames; ++i) {
        for (int y = 0; y < kH; ++y)
            for (int x = 0; x < kW; ++x) {
                rng = rng * 1664525u + 1013904223u;
                uint8_t* p = &px[(size_t(y) * kW + x) * 3];
                p[0] = uint8_t(40 + x / 4 + (rng >> 28));
                p[1] = uint8_t(60 + y / 3 + ((rng >> 24) & 15));
                p[2] = uint8_t(90 + ((rng >> 20) & 15));
            }
        if (visible_frame(i)) {
            for (int y = 0; y < kSide; ++y)
                for (int x = 0; x < kSide; ++x) {
                    uint8_t* p = &px[(size_t(object_y(i) + y) * kW + object_x(i) + x) * 3];
                    const bool check = ((x / 6) + (y / 6)) % 2;
                    p[0] = check ? 250 : 200;
                    p[1] = check ? 140 : 30;
                    p[2] = check ? 20 : 60;
                }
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

std::string tiny() { return exot_test::testdata_dir() + "/tiny.exot"; }
std::string exot() { return "'" + exot_test::exot_bin() + "'"; }
std::string q(const std::string& s) { return "'" + s + "'"; }
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

int run(const std::string& args, std::string* out) {
    const int rc = exot_test::run(exot() + " " + args, out);
    INFO(args);
    INFO(*out);
    return rc;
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
    REQUIRE(exot_test::file_exists(tiny()));
    const std::string seq = make_sequence(), cfg = work_dir() + "/options.txt";
    std::string out;
    int rc = run("calibrate --weights " + q(tiny()) + " --data " + q(seq) +
                     " --epsilons 0.01,0.02 --exit-window 5 --threads 1 --out " + q(cfg),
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

    // track picks every value up ...
    const std::string res = work_dir() + "/results.tsv";
    const std::string track = "track --weights " + q(tiny()) + " --frames " + q(seq) + " --init " +
                              std::to_string(object_x(0)) + "," + std::to_string(object_y(0)) + ",24,24 --threads 1 "
                              "--quiet --out " + q(res) + " --config " + q(cfg);
    rc = run(track, &out);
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
    rc = run(track + " --exit-threshold 0.5 --exit-window 3 --epsilon 0.04", &out);
    REQUIRE(rc == 0);
    CHECK(contains(out, "exit decision: epsilon 0.04, moving average over 3 frames, exit below 0.5"));
}

TEST_CASE("calibrate --halve halves the best epsilon; --data repeats") {
    const std::string seq = make_sequence(), cfg = work_dir() + "/halved.txt";
    std::string out;
    const int rc = run("calibrate --weights " + q(tiny()) + " --data " + q(seq) + " --data " + q(seq) +
                           " --epsilons 0.02 --halve --threads 1 --out " + q(cfg),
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
    const std::string w = " --weights " + q(tiny());
    CHECK(run("calibrate" + w, &out) == 2);
    CHECK(contains(out, "--data DIR is required"));
    CHECK(run("calibrate --data " + q(seq), &out) == 2);
    CHECK(contains(out, "--weights is required"));
    CHECK(run("calibrate" + w + " --data " + q(seq) + " --epsilons 0.01,abc", &out) == 2);
    CHECK(contains(out, "--epsilons must be a finite number, got 'abc'"));
    CHECK(run("calibrate" + w + " --data " + q(seq) + " --epsilons ''", &out) == 2);
    CHECK(run("calibrate" + w + " --data " + q(seq) + " --epsilons 0.01,", &out) == 2);
    CHECK(run("calibrate" + w + " --data " + q(seq) + " --epsilons=-0.01", &out) == 2);
    CHECK(contains(out, "must be >= 0"));
    CHECK(run("calibrate" + w + " --data " + q(seq) + " --bogus 1", &out) == 2);
    CHECK(run("calibrate" + w + " --data " + q(seq) + " --threads 0", &out) == 2);
    CHECK(run("calibrate" + w + " --data " + q(work_dir() + "/missing"), &out) == 1);
    CHECK(contains(out, "folder not found"));
    CHECK(run("calibrate --help", &out) == 0);
    CHECK(contains(out, "--halve"));

    const std::string track = "track" + w + " --frames " + q(seq) + " --init 20,40,24,24 --quiet --out " +
                              q(work_dir() + "/r.tsv");
    CHECK(run(track + " --config " + q(work_dir() + "/none.txt"), &out) == 1);
    CHECK(contains(out, "cannot open the options file"));
    const std::string bad = work_dir() + "/bad_options.txt";
    std::ofstream(bad) << "odin_epsilon = 0.01\nthreshold = 3\n";
    CHECK(run(track + " --config " + q(bad), &out) == 1);
    CHECK(contains(out, ":2: unknown key 'threshold'"));
}
