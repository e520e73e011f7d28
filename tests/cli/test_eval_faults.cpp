// `exot eval` under faults: sequence names that would make two outputs one file, a planted
// symlink where a temporary could be, a full disk, a progress file on a device, and the parent
// of `--jobs 2` killed (its children end with it and leave no file that looks complete).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/cli_runner.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/stb_write.h"
#include "tests/support/synthetic_frames.h"
#include "tests/support/test_support.h"
#include "tracker/eval/eval_files.h"

namespace fs = std::filesystem;
using namespace exot_test;

namespace {

const ScratchDir scratch("eval_faults");
constexpr int kW = 64, kH = 48;


std::string slurp(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

// A TREK-150-style sequence folder of `frames` frames with a visible target.
void make_sequence(const std::string& dir, int frames, uint32_t seed) {
    fs::create_directories(dir + "/img");
    std::ofstream gt(dir + "/groundtruth_rect.txt");
    uint32_t rng = seed;
    std::vector<uint8_t> px(size_t(kW) * kH * 3);
    for (int i = 0; i < frames; ++i) {
        draw_noisy_gradient(px, kW, kH, 2, 1, &rng);
        draw_checker_square(px, kW, 10 + i % 20, 12, 14, 4);
        gt << 10 + i % 20 << ",12,14,14\n";
        char name[64];
        std::snprintf(name, sizeof name, "/img/%08d.png", i + 1);
        REQUIRE(stbi_write_png((dir + name).c_str(), kW, kH, 3, px.data(), kW * 3) != 0);
    }
}

std::string eval(const std::string& root, const std::string& out, const std::string& extra = "") {
    return "eval --weights " + quoted(tiny_weights_path()) + " --dataset trek150 --root " + quoted(root) + " --out " +
           quoted(out) + " --threads 1 --no-plots " + extra;
}

}  // namespace

TEST_CASE("sequence names whose outputs would be one file are refused before tracking") {
    const std::string root = scratch.fresh("collide_root");
    make_sequence(root + "/x", 4, 1);
    make_sequence(root + "/x_scores", 4, 2);
    const std::string out = scratch.fresh("collide_out");
    std::string msg;
    CHECK(run_exot(eval(root, out), &msg) == 2);
    CHECK(contains(msg, "sequence 'x' and sequence 'x_scores' would both write " + out + "/x_scores.txt"));
    CHECK_FALSE(fs::exists(out + "/x.txt"));

    const std::string root2 = scratch.fresh("summary_root");
    make_sequence(root2 + "/summary", 4, 3);
    CHECK(run_exot(eval(root2, out), &msg) == 2);
    CHECK(contains(msg, "would both write " + out + "/summary.txt"));

    // --json onto a sequence's result file is the same collision.
    const std::string root3 = scratch.fresh("json_root");
    make_sequence(root3 + "/a", 4, 4);
    CHECK(run_exot(eval(root3, out, "--json " + quoted(out + "/a.txt")), &msg) == 2);
    CHECK(contains(msg, "would both write " + out + "/a.txt"));
    // Names that do not collide run.
    CHECK(run_exot(eval(root3, out), &msg) == 0);
}

TEST_CASE("a planted .part symlink is never written through; --progress-file on a device is refused") {
    const std::string root = scratch.fresh("planted_root");
    make_sequence(root + "/a", 4, 5);
    const std::string out = scratch.fresh("planted_out");
    const std::string victim = scratch.path() + "/victim.txt";
    std::ofstream(victim) << "keep me\n";
    // The temporaries' names of older versions.
    for (const std::string& p : {out + "/a.txt.part", out + "/a_scores.txt.part", out + "/summary.txt.part"})
        fs::create_symlink(victim, p);
    std::string msg;
    CHECK(run_exot(eval(root, out), &msg) == 0);
    CHECK(slurp(victim) == "keep me\n");
    CHECK(fs::is_regular_file(out + "/a.txt"));

    // A device of our own, as /dev/full: a faulty build must not replace the machine's.
    const std::string dev = scratch.full_device();
    if (dev.empty()) {
        MESSAGE("cannot make a device node here (not root): --progress-file on a device is not checked");
        return;
    }
    CHECK(run_exot(eval(root, out, "--child --sequences a --progress-file " + quoted(dev)), &msg) == 1);
    CHECK(contains(msg, dev + ": refusing to replace a device"));
    struct stat st;
    REQUIRE(::lstat(dev.c_str(), &st) == 0);
    CHECK(S_ISCHR(st.st_mode));
}

TEST_CASE("a full disk: eval fails naming the file and leaves no empty summary") {
    const std::string root = scratch.fresh("full_root");
    make_sequence(root + "/a", 6, 6);
    const std::string out = scratch.fresh("full_out");
    std::string msg;
    // Every write past 1 KiB fails (RLIMIT_FSIZE, as a full disk): the per-sequence files fit,
    // the summary does not.
    const int rc = run("trap '' XFSZ; ulimit -f 1; exec " + quoted(exot_bin()) + " " + eval(root, out), &msg);
    CHECK(rc == 1);
    CHECK(contains(msg, ": write failed"));
    CHECK_FALSE(fs::exists(out + "/summary.txt"));
    for (const auto& e : fs::recursive_directory_iterator(out)) CHECK_FALSE(contains(e.path().string(), ".part"));
}

TEST_CASE("killing the parent of --jobs 2 ends the children; no partial file is taken for complete") {
    const std::string root = scratch.fresh("jobs_root");
    make_sequence(root + "/a", 2000, 7);
    make_sequence(root + "/b", 2000, 8);
    const std::string out = scratch.fresh("jobs_out");
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
        const std::string cmd = "exec " + quoted(exot_bin()) + " " + eval(root, out, "--jobs 2") + " >/dev/null 2>&1";
        execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    // Wait until both children run (they are listed under the parent in /proc).
    std::vector<pid_t> children;
    for (int i = 0; i < 600 && children.size() < 2; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        children.clear();
        std::ifstream f("/proc/" + std::to_string(pid) + "/task/" + std::to_string(pid) + "/children");
        for (pid_t c; f >> c;) children.push_back(c);
    }
    REQUIRE(children.size() == 2);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    ::kill(pid, SIGKILL);
    int st = 0;
    ::waitpid(pid, &st, 0);
    // The children get SIGTERM when their parent dies.
    bool gone = false;
    for (int i = 0; i < 100 && !gone; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        gone = true;
        for (pid_t c : children) {
            std::ifstream stat_file("/proc/" + std::to_string(c) + "/stat");
            std::string line;
            std::getline(stat_file, line);
            // Gone, or a zombie waiting for init to reap it.
            if (!line.empty() && !contains(line, ") Z ")) gone = false;
        }
    }
    CHECK(gone);
    for (pid_t c : children) ::kill(c, SIGKILL);  // whatever is left of a faulty build
    // Whatever was written is complete: every result file under its real name reads back whole.
    for (const char* seq : {"a", "b"}) {
        if (!fs::exists(exot::run_scores_path(out, seq))) continue;
        CHECK_NOTHROW(exot::read_sequence_run(out, seq, 2000));
    }
    for (const auto& e : fs::recursive_directory_iterator(out)) {
        const std::string name = e.path().filename().string();
        if (e.is_regular_file() && name.size() > 4 && name.substr(name.size() - 4) == ".txt" && !contains(name, "_time"))
            CHECK(!contains(name, ".part"));
    }
}
