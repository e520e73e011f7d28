// The tracker options file written by `exot calibrate` and read by `exot track --config`.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

#include "tests/support/test_support.h"
#include "tracker/io/options_file.h"

using namespace exot;

namespace {

std::string path_for(const std::string& name) {
    return exot_test::testdata_dir() + "/options_" + std::to_string(::getpid()) + "_" + name;
}

std::string write_text(const std::string& name, const std::string& text) {
    const std::string p = path_for(name);
    exot_test::write_text(p, text);
    return p;
}

std::string error_of(const std::string& path) {
    TrackerOptions o;
    try {
        read_options_file(path, o);
    } catch (const std::runtime_error& e) {
        std::remove(path.c_str());
        return e.what();
    }
    std::remove(path.c_str());
    return "";
}

}  // namespace

TEST_CASE("options file: write then read gives the same values") {
    TrackerOptions o;
    o.epsilon = 0.005;
    o.exit_threshold = 2.395092487335205;  // written with enough digits to read back exactly
    o.exit_window = 17;
    const std::string p = path_for("roundtrip");
    write_options_file(p, o, "made by a test\nsecond line");
    std::ifstream f(p);
    const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    CHECK(text == "# made by a test\n# second line\nodin_epsilon = 0.005\nexit_threshold = 2.395092487335205\n"
                  "exit_window = 17\n");
    TrackerOptions r;
    read_options_file(p, r);
    CHECK(r.epsilon == 0.005);
    CHECK(r.exit_threshold == o.exit_threshold);
    CHECK(r.exit_window == 17);
    std::remove(p.c_str());

    TrackerOptions unset;
    CHECK_THROWS_AS(write_options_file(p, unset), std::invalid_argument);
}

TEST_CASE("options file: the tracker settings calibrate records (hold, hold threshold, hysteresis) round trip") {
    TrackerOptions o;
    o.epsilon = 0.08;
    o.exit_threshold = -0.733301680535078;
    o.exit_window = 8;
    o.exit_hold = 1;
    o.hold_threshold = -1.4379124343395233;
    o.exit_frames_on = 2;
    o.exit_frames_off = 3;
    const std::string p = path_for("settings");
    write_options_file(p, o);
    std::ifstream f(p);
    const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    CHECK(text == "odin_epsilon = 0.08\nexit_threshold = -0.733301680535078\nexit_window = 8\nexit_hold = 1\n"
                  "hold_threshold = -1.4379124343395233\nexit_frames_on = 2\nexit_frames_off = 3\n");
    TrackerOptions r;
    read_options_file(p, r);
    CHECK(r.exit_hold == 1);
    CHECK(r.hold_threshold == o.hold_threshold);
    CHECK(r.exit_frames_on == 2);
    CHECK(r.exit_frames_off == 3);
    std::remove(p.c_str());
    CHECK(exot_test::contains(error_of(write_text("hold2", "exit_hold = 2\n")), "exit_hold must be an integer in 0..1"));
    CHECK(exot_test::contains(error_of(write_text("on0", "exit_frames_on = 0\n")), "exit_frames_on must be an integer in 1.."));
    CHECK(exot_test::contains(error_of(write_text("holdnan", "hold_threshold = nan\n")), "must be a finite number"));
}

TEST_CASE("options file: comments, blanks, spacing; missing keys keep the caller's values") {
    const std::string p = write_text("partial", "# header\n\n   exit_threshold=0.5   # trailing comment\n\t\n");
    TrackerOptions o;
    o.epsilon = 0.04;
    o.exit_window = 7;
    read_options_file(p, o);
    CHECK(o.exit_threshold == 0.5);
    CHECK(o.epsilon == 0.04);
    CHECK(o.exit_window == 7);
    std::remove(p.c_str());
}

TEST_CASE("options file: bad content is reported with file and line") {
    struct Bad {
        const char* name;
        const char* content;
        const char* message;
    };
    const Bad cases[] = {
        {"unknown", "odin_epsilon = 0.01\nepsilon = 0.02\n", ":2: unknown key 'epsilon'"},
        {"twice", "exit_window = 3\nexit_window = 4\n", ":2: 'exit_window' is set twice"},
        {"noeq", "odin_epsilon 0.01\n", ":1: expected 'key = value'"},
        {"neg", "odin_epsilon = -0.01\n", ":1: odin_epsilon must be >= 0"},
        {"nan", "exit_threshold = nan\n", ":1: exit_threshold must be a finite number"},
        {"window", "exit_window = 2.5\n", ":1: exit_window must be an integer"},
        {"window0", "exit_window = 0\n", ":1: exit_window must be an integer"},
        {"empty_value", "exit_threshold =\n", ":1: exit_threshold must be a finite number"},
    };
    for (const Bad& c : cases) {
        INFO(c.name);
        CHECK(exot_test::contains(error_of(write_text(c.name, c.content)), c.message));
    }
    CHECK(exot_test::contains(error_of(path_for("does_not_exist")), "cannot open the options file"));
}
