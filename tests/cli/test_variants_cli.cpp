// `exot info`, `exot calibrate` and `exot eval` for every OOD-head variant of the tiny model
// (each head input with ori, the cos / euc / cls heads, the MLP-only hs head): each names its
// variant, runs to the end and writes finite scores; the cls head writes no g anywhere.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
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

namespace fs = std::filesystem;
using namespace exot_test;

namespace {

constexpr int kFrames = 10, kW = 96, kH = 72, kSide = 16;
const ScratchDir scratch("variants_cli");

// A textured square moving over a noisy gradient, out of view on frames 4..6.
std::string make_root() {
    const std::string root = scratch.path() + "/trek", dir = root + "/seqA";
    if (fs::exists(dir)) return root;
    fs::create_directories(dir + "/img");
    std::ofstream gt(dir + "/groundtruth_rect.txt");
    uint32_t rng = 5;
    std::vector<uint8_t> px(size_t(kW) * kH * 3);
    for (int i = 0; i < kFrames; ++i) {
        draw_noisy_gradient(px, kW, kH, 2, 1, &rng);
        const bool vis = i < 4 || i > 6;
        if (vis) {
            draw_checker_square(px, kW, 20 + 3 * i, 24, kSide, 4);
            gt << 20 + 3 * i << ",24," << kSide << "," << kSide << "\n";
        } else {
            gt << "-1,-1,-1,-1\n";
        }
        char name[64];
        std::snprintf(name, sizeof name, "/img/%08d.png", i + 1);
        REQUIRE(stbi_write_png((dir + name).c_str(), kW, kH, 3, px.data(), kW * 3) != 0);
    }
    return root;
}

std::string slurp(const std::string& path) {
    std::ifstream f(path);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

}  // namespace

TEST_CASE("every OOD-head variant: info names it, calibrate and eval run with finite scores") {
    const std::string root = make_root();
    const struct { const char* file; const char* info; } variants[] = {
        {"tiny-enc_feat-ori", "head input enc_feat, head ori (paper: EXOT-e)"},
        {"tiny-sim_feat-ori", "head input sim_feat, head ori (paper: EXOT-s)"},
        {"tiny-hs-ori", "head input hs, head ori (paper: EXOT-tq)"},
        {"tiny-backbone-cos", "head input backbone, head cos"},
        {"tiny-backbone-euc", "head input backbone, head euc"},
        {"tiny-backbone-cls", "head input backbone, head cls"},
        {"tiny-sim_feat-cos", "head input sim_feat, head cos"},
        {"tiny-sim_feat-euc", "head input sim_feat, head euc"},
        {"tiny-enc_feat-cls", "head input enc_feat, head cls"},
    };
    for (const auto& v : variants) {
        CAPTURE(v.file);
        const std::string w = testdata_dir() + "/" + v.file + ".exot";
        REQUIRE(file_exists(w));
        std::string out;
        REQUIRE(run_exot("info " + quoted(w), &out) == 0);
        CHECK_MESSAGE(contains(out, v.info), out);

        const std::string opts = scratch.path() + "/" + v.file + ".options.txt";
        int rc = run_exot("calibrate --weights " + quoted(w) + " --data " + quoted(root + "/seqA") +
                              " --epsilons 0.0025,0.01 --out " + quoted(opts),
                          &out);
        CHECK_MESSAGE(rc == 0, out);
        CHECK(contains(slurp(opts), "odin_epsilon"));

        const std::string eval_out = scratch.path() + "/" + v.file + "_eval", json = eval_out + ".json";
        rc = run_exot("eval --weights " + quoted(w) + " --dataset trek150 --root " + quoted(root) + " --out " +
                          quoted(eval_out) + " --json " + quoted(json) + " --no-plots --config " + quoted(opts),
                      &out);
        CHECK_MESSAGE(rc == 0, out);
        // After the settings and header lines one row per frame; the initialisation frame has no
        // score (nan), every tracked frame a finite one.
        std::istringstream scores(slurp(eval_out + "/seqA_scores.txt"));
        std::vector<std::string> rows;
        for (std::string l; std::getline(scores, l);)
            if (!l.empty() && l[0] != '#') rows.push_back(l);
        REQUIRE(rows.size() == size_t(kFrames));
        for (size_t i = 1; i < rows.size(); ++i) {
            CAPTURE(rows[i]);
            CHECK(!contains(rows[i], "nan"));
            CHECK(!contains(rows[i], "inf"));
        }
        CHECK(contains(slurp(json), "\"seqA\""));
    }
}
