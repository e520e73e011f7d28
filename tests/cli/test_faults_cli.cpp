// Faults in normal operation that must not crash, hang, corrupt or lie (`exot track` and
// `exot bench`): the weights file replaced while a run is in progress, an output that is an
// input, text inputs that are devices, FIFOs or huge, outputs on a full disk or a device, and a
// failed start next to an existing results.tsv.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "tests/support/cli_runner.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;
using namespace exot_test;

namespace {

const ScratchDir scratch("faults_cli");


std::string track(const std::string& weights, const std::string& args) {
    return "track --weights " + quoted(weights) + " --threads 1 --quiet " + args;
}

std::string slurp(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

// A private copy of the tiny model (tests below overwrite it).
std::string weights_copy(const std::string& name) {
    const std::string p = scratch.path() + "/" + name;
    fs::create_directories(scratch.path());
    fs::copy_file(tiny_weights_path(), p, fs::copy_options::overwrite_existing);
    return p;
}

// A frame folder of `n` frames cycling through the demo clip (symlinks), with its init.txt.
std::string long_clip(int n) {
    const std::string dir = scratch.path() + "/long_clip_" + std::to_string(n);
    if (fs::exists(dir)) return dir;
    fs::create_directories(dir);
    for (int i = 0; i < n; ++i) {
        char name[64];
        std::snprintf(name, sizeof name, "/frame_%05d.png", i);
        char src[64];
        std::snprintf(src, sizeof src, "/frame_%04d.png", i % 40);
        fs::create_symlink(fs::absolute(demo_clip_dir() + src), dir + name);
    }
    fs::copy_file(demo_clip_dir() + "/init.txt", dir + "/init.txt");
    return dir;
}

// The JSONL without what differs between two runs: the times and the end record's timing.
std::string without_ms(const std::string& jsonl) {
    return std::regex_replace(jsonl, std::regex("\"(ms|ms_read|ms_network|t_capture|t_done|t_done_wall)\":[0-9.e+-]+"), "");
}

size_t frame_records(const std::string& jsonl) {
    size_t n = 0;
    for (size_t at = jsonl.find("{\"frame\":"); at != std::string::npos; at = jsonl.find("\n{\"frame\":", at + 1)) ++n;
    return n;
}

std::vector<std::string> part_files(const std::string& dir) {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(dir))
        if (contains(e.path().filename().string(), ".part")) v.push_back(e.path().string());
    return v;
}

bool is_char_device(const char* path) {
    struct stat st;
    return ::lstat(path, &st) == 0 && S_ISCHR(st.st_mode);
}

}  // namespace

TEST_CASE("replacing and truncating the weights file while track runs changes nothing: no SIGBUS, same results") {
    const std::string clip = long_clip(400);
    const std::string ref_weights = weights_copy("ref.exot");
    const std::string ref_file = scratch.path() + "/ref.jsonl";
    std::string msg;
    REQUIRE(run("{ " + quoted(exot_bin()) + " " + track(ref_weights, "--frames " + quoted(clip) + " --jsonl") + " >" +
                    quoted(ref_file) + " 2>/dev/null; }",
                &msg) == 0);
    const std::string ref = slurp(ref_file);

    const std::string w = weights_copy("replaced.exot");
    const std::string cmd = quoted(exot_bin()) + " " + track(w, "--frames " + quoted(clip) + " --jsonl") + " 2>/dev/null";
    FILE* p = ::popen(cmd.c_str(), "r");
    REQUIRE(p != nullptr);
    std::string got;
    char line[4096];
    for (int i = 0; i < 3 && std::fgets(line, sizeof line, p); ++i) got += line;
    // The model is loaded and frames are being tracked: rewrite every byte in place (as cp does
    // onto an existing file), then cut the file to nothing.
    {
        std::ofstream f(w, std::ios::binary | std::ios::in | std::ios::out);
        const std::string junk(fs::file_size(w), '\xAB');
        f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
    }
    fs::resize_file(w, 0);
    while (std::fgets(line, sizeof line, p)) got += line;
    const int st = ::pclose(p);
    REQUIRE(WIFEXITED(st));
    CHECK(WEXITSTATUS(st) == 0);
    CHECK(frame_records(got) == 400);
    CHECK(frame_records(ref) == 400);
    CHECK(without_ms(got) == without_ms(ref));
}

TEST_CASE("an output that is an input is refused before anything is written") {
    const std::string w = weights_copy("inout.exot");
    const std::string before = slurp(w);
    std::string out;
    CHECK(run_exot(track(w, "--frames " + quoted(demo_clip_dir()) + " --out " + quoted(w)), &out) == 2);
    CHECK(contains(out, "--out " + w + " is also the input --weights"));
    // Another spelling of the same file is the same file.
    const std::string link = scratch.path() + "/inout_link.exot";
    fs::remove(link);
    fs::create_symlink(w, link);
    CHECK(run_exot(track(w, "--frames " + quoted(demo_clip_dir()) + " --out " + quoted(link)), &out) == 2);
    CHECK(contains(out, "is also the input --weights"));
    CHECK(run_exot(track(w, "--frames " + quoted(demo_clip_dir()) + " --visualize " + quoted(demo_clip_dir())), &out) == 2);
    CHECK(contains(out, "is also the input --frames"));
    CHECK(run_exot(track(w, "--frames " + quoted(demo_clip_dir()) + " --jsonl --dump " + quoted(demo_clip_dir())), &out) == 2);
    CHECK(contains(out, "is also the input --frames"));
    const std::string cfg = scratch.path() + "/inout_options.txt";
    std::ofstream(cfg) << "odin_epsilon = 0.001\n";
    CHECK(run_exot(track(w, "--frames " + quoted(demo_clip_dir()) + " --config " + quoted(cfg) + " --out " + quoted(cfg)),
                   &out) == 2);
    CHECK(contains(out, "is also the input --config"));
    const std::string res = scratch.path() + "/twice.mp4";
    CHECK(run_exot(track(w, "--frames " + quoted(demo_clip_dir()) + " --out " + quoted(res) + " --visualize " +
                               quoted(res)),
                   &out) == 2);
    CHECK(contains(out, "are the same path"));
    CHECK(slurp(w) == before);
    CHECK(run_exot("bench --weights " + quoted(w) + " --frames-count 1 --no-baseline --json " + quoted(w), &out) == 2);
    CHECK(slurp(w) == before);
}

TEST_CASE("text inputs: a device, a FIFO with no writer or a huge file give a clear error at once") {
    const std::string w = tiny_weights_path();
    const std::string frames = " --frames " + quoted(demo_clip_dir()) + " --out " + quoted(scratch.path() + "/t.tsv");
    std::string out;
    // `timeout` turns a hang into a failure instead of a stuck test.
    CHECK(run("timeout 60 " + quoted(exot_bin()) + " " + track(w, frames + " --config /dev/zero"), &out) == 1);
    CHECK(contains(out, "/dev/zero: the options file is not a regular file"));
    const std::string fifo = scratch.path() + "/options.fifo";
    fs::create_directories(scratch.path());
    ::unlink(fifo.c_str());
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    CHECK(run("timeout 60 " + quoted(exot_bin()) + " " + track(w, frames + " --config " + quoted(fifo)), &out) == 1);
    CHECK(contains(out, fifo + ": the options file is not a regular file"));
    const std::string huge = scratch.path() + "/huge_options.txt";
    {
        std::ofstream(huge) << "odin_epsilon = 0.001\n";
        fs::resize_file(huge, (size_t(64) << 20) + 1);  // sparse: no disk used
    }
    CHECK(run("timeout 60 " + quoted(exot_bin()) + " " + track(w, frames + " --config " + quoted(huge)), &out) == 1);
    CHECK(contains(out, "the options file is larger than 64 MiB"));

    // init.txt as a FIFO in a frame folder.
    const std::string dir = scratch.path() + "/fifo_init";
    fs::create_directories(dir);
    fs::copy_file(demo_clip_dir() + "/frame_0000.png", dir + "/frame_0000.png", fs::copy_options::overwrite_existing);
    fs::copy_file(demo_clip_dir() + "/frame_0001.png", dir + "/frame_0001.png", fs::copy_options::overwrite_existing);
    ::unlink((dir + "/init.txt").c_str());
    REQUIRE(::mkfifo((dir + "/init.txt").c_str(), 0600) == 0);
    CHECK(run("timeout 60 " + quoted(exot_bin()) + " " + track(w, "--frames " + quoted(dir) + " --jsonl"), &out) == 1);
    CHECK(contains(out, dir + "/init.txt: the initial box file is not a regular file"));
}

TEST_CASE("outputs on a device are refused, the device is left alone") {
    // A device of our own, as /dev/full: a faulty build must not replace the machine's.
    const std::string dev = scratch.full_device();
    if (dev.empty()) {
        MESSAGE("cannot make a device node here (not root): outputs on a device are not checked");
        return;
    }
    std::string out;
    CHECK(run_exot("bench --weights " + quoted(tiny_weights_path()) + " --frames-count 1 --no-baseline --json " +
                       quoted(dev),
                   &out) == 1);
    CHECK(contains(out, dev + ": refusing to replace a device with an output file"));
    CHECK_FALSE(contains(out, "wrote"));
    CHECK(run_exot(track(tiny_weights_path(), "--frames " + quoted(demo_clip_dir()) + " --out " + quoted(dev)), &out) ==
          1);
    CHECK(contains(out, dev + ": refusing to replace a device"));
    CHECK(is_char_device(dev.c_str()));
}

TEST_CASE("a full disk: the write error names the file, the exit is non-zero, no cut file is left") {
    const std::string dir = scratch.fresh("full_disk");
    const std::string res = dir + "/results.tsv";
    std::string out;
    // RLIMIT_FSIZE (ulimit -f, in KiB) makes every write past 2 KiB fail with EFBIG, as a full
    // disk fails with ENOSPC; SIGXFSZ is ignored so the write returns the error.
    const int rc = run("trap '' XFSZ; ulimit -f 2; exec " + quoted(exot_bin()) + " " +
                           track(tiny_weights_path(), "--frames " + quoted(demo_clip_dir()) + " --out " + quoted(res)),
                       &out);
    CHECK(rc == 1);
    CHECK(contains(out, res + ": write failed"));
    CHECK_FALSE(fs::exists(res));
    CHECK(part_files(dir).empty());

    // A real full file system where this user may mount one (root in CI): a 16 KiB tmpfs.
    const std::string mnt = scratch.fresh("tmpfs");
    if (run("mount -t tmpfs -o size=16k exot_full_disk " + quoted(mnt) + " 2>/dev/null", &out) != 0) {
        MESSAGE("cannot mount a tmpfs here (not root?): the full file system case is covered by RLIMIT_FSIZE only");
        return;
    }
    std::ofstream(mnt + "/results.tsv") << "an older complete file\n";
    // 400 rows (about 45 KB) do not fit.
    const int rc2 = run_exot(track(tiny_weights_path(), "--frames " + quoted(long_clip(400)) + " --out " +
                                                            quoted(mnt + "/results.tsv")),
                             &out);
    const std::string kept = slurp(mnt + "/results.tsv");
    const std::vector<std::string> parts = part_files(mnt);
    std::string umount_msg;
    run("umount " + quoted(mnt), &umount_msg);
    CHECK(rc2 == 1);
    CHECK(contains(out, mnt + "/results.tsv: write failed: No space left on device"));
    CHECK(kept == "an older complete file\n");
    CHECK(parts.empty());
}

TEST_CASE("a failed start leaves an existing results.tsv as it was") {
    const std::string dir = scratch.fresh("failed_start");
    fs::create_directories(dir + "/frames");
    std::ofstream(dir + "/frames/frame_0000.png") << "not a picture";  // the first frame cannot be read
    fs::copy_file(demo_clip_dir() + "/frame_0001.png", dir + "/frames/frame_0001.png");
    std::ofstream(dir + "/frames/init.txt") << "32,102,56,56\n";
    const std::string res = dir + "/results.tsv";
    std::ofstream(res) << "frame\tx\n0\t1\n";
    std::string out;
    CHECK(run_exot(track(tiny_weights_path(), "--frames " + quoted(dir + "/frames") + " --out " + quoted(res)), &out) ==
          1);
    CHECK(slurp(res) == "frame\tx\n0\t1\n");
    CHECK(part_files(dir).empty());
    // --visualize into a folder that cannot be made: also after --out was opened.
    std::ofstream(dir + "/blocker") << "a file";
    CHECK(run_exot(track(tiny_weights_path(), "--frames " + quoted(demo_clip_dir()) + " --out " + quoted(res) +
                                                  " --visualize " + quoted(dir + "/blocker/vis")),
                   &out) != 0);
    CHECK(slurp(res) == "frame\tx\n0\t1\n");
    CHECK(part_files(dir).empty());
    // A run that works replaces it with the complete table.
    CHECK(run_exot(track(tiny_weights_path(), "--frames " + quoted(demo_clip_dir()) + " --out " + quoted(res)), &out) ==
          0);
    const std::string table = slurp(res);
    CHECK(std::count(table.begin(), table.end(), '\n') == 41);
}

TEST_CASE("a planted symlink where a temporary could be is never followed") {
    const std::string dir = scratch.fresh("planted");
    const std::string victim = dir + "/victim.txt";
    std::ofstream(victim) << "keep me\n";
    const std::string res = dir + "/results.tsv";
    // The names the writers of older versions used for their temporaries.
    fs::create_symlink(victim, res + ".part");
    std::string out;
    CHECK(run_exot(track(tiny_weights_path(), "--frames " + quoted(demo_clip_dir()) + " --out " + quoted(res)), &out) ==
          0);
    CHECK(slurp(victim) == "keep me\n");
    CHECK(fs::is_symlink(res + ".part"));
    // A symlink at the output name itself is refused, not written through or replaced.
    fs::remove(res);
    fs::create_symlink(victim, res);
    CHECK(run_exot(track(tiny_weights_path(), "--frames " + quoted(demo_clip_dir()) + " --out " + quoted(res)), &out) ==
          1);
    CHECK(contains(out, res + ": refusing to replace a symbolic link"));
    CHECK(slurp(victim) == "keep me\n");
}

TEST_CASE("calibrate --out onto its weights or a device is refused before the passes") {
    const std::string w = weights_copy("calibrate_in.exot");
    const std::string before = slurp(w);
    std::string out;
    CHECK(run_exot("calibrate --weights " + quoted(w) + " --data " + quoted(demo_clip_dir()) + " --out " + quoted(w),
                   &out) == 2);
    CHECK(contains(out, "--out " + w + " is also the input --weights"));
    const std::string dev = scratch.full_device();
    if (!dev.empty()) {
        CHECK(run_exot("calibrate --weights " + quoted(w) + " --data " + quoted(demo_clip_dir()) + " --out " +
                           quoted(dev),
                       &out) == 1);
        CHECK(contains(out, dev + ": refusing to replace a device"));
        CHECK(is_char_device(dev.c_str()));
    }
    CHECK(slurp(w) == before);
}
