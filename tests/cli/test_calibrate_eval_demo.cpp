// calibrate then eval on data/demo with the demo model (its exit_hold = 1): the options file
// calibrate writes promises a TPR of the exit flag over the visible frames; eval with that
// file on the same data must see it, frame for frame. (The epsilon grid is cut to two values
// to keep the test short; what is checked is where phi and the hold land.)
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/support/cli_runner.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/test_support.h"
#include "tracker/io/options_file.h"

using namespace exot_test;

namespace {

const ScratchDir scratch("calibrate_eval_demo");
const std::string kDemo = std::string(EXOT_SOURCE_DIR) + "/data/demo";
const std::string kModel = std::string(EXOT_SOURCE_DIR) + "/models/exot-s.exot";

// The number after `key` in `s`; NaN when absent.
double number_after(const std::string& s, const std::string& key) {
    const size_t at = s.find(key);
    return at == std::string::npos ? NAN : std::strtod(s.c_str() + at + key.size(), nullptr);
}

}  // namespace

TEST_CASE("calibrate then eval --config on data/demo: eval's exit flag keeps the TPR the file promises") {
    REQUIRE(file_exists(kModel));
    std::filesystem::create_directories(scratch.path());
    const std::string cfg = scratch.path() + "/options.txt";
    std::string out;
    const int rc = run_exot("calibrate --weights " + quoted(kModel) + " --data " + quoted(kDemo) +
                                " --epsilons 0.04,0.08 --threads 1 --out " + quoted(cfg),
                            &out);
    INFO(out);
    REQUIRE(rc == 0);
    CHECK(contains(out, "tracker settings: exit_hold 1 (the weights file's)"));
    CHECK(contains(out, "exot calibrate: round 0/8: hold at "));
    const std::string file = read_text(cfg);
    const double target = number_after(file, "(target TPR ");
    const double promised = number_after(file, "pooled over frames: TPR ");
    REQUIRE(target == 0.95);
    REQUIRE(promised >= target);
    exot::TrackerOptions o;
    exot::read_options_file(cfg, o);
    CHECK(o.exit_hold == 1);
    CHECK(std::isfinite(o.hold_threshold));

    const std::string ev = scratch.path() + "/eval";
    REQUIRE(run_exot("eval --weights " + quoted(kModel) + " --dataset trek150 --root " + quoted(kDemo) + " --out " +
                         quoted(ev) + " --config " + quoted(cfg) + " --no-plots --threads 1",
                     &out) == 0);
    // "EXOT's decision pooled over all tracked frames: TPR 95.0% (399 of 420 visible frames ..."
    const std::string key = "EXOT's decision pooled over all tracked frames: TPR ";
    REQUIRE(contains(out, key));
    const size_t at = out.find("(", out.find(key));
    unsigned kept = 0, visible = 0;
    REQUIRE(std::sscanf(out.c_str() + at, "(%u of %u visible", &kept, &visible) == 2);
    REQUIRE(visible > 0);
    // The promise, within the rounding of one frame, and exactly the pooled TPR calibrate computed
    // (the file gives it with 4 decimals).
    CHECK(kept + 1 >= static_cast<unsigned>(std::ceil(target * visible - 1e-9)));
    CHECK(std::fabs(double(kept) / visible - promised) < 0.5e-4 + 1e-12);
}
