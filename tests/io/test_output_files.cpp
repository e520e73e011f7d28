// The complete-or-absent output writer (tracker/io/atomic_file.h), the bounded text reader
// (tracker/io/text_file.h), the output-over-input check (tracker/io/output_paths.h) and the
// fixed-memory median of frame times (tracker/io/frame_time_median.h).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/support/scratch_dir.h"
#include "tracker/io/atomic_file.h"
#include "tracker/io/frame_time_median.h"
#include "tracker/io/output_paths.h"
#include "tracker/io/text_file.h"

namespace fs = std::filesystem;
using namespace exot;

namespace {

const exot_test::ScratchDir scratch("output_files");

std::string slurp(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

size_t entries(const std::string& dir) {
    return static_cast<size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

}  // namespace

TEST_CASE("AtomicFile: the target appears only on commit, complete; an abandoned file leaves nothing") {
    const std::string dir = scratch.fresh("atomic");
    const std::string p = dir + "/out.txt";
    std::ofstream(p) << "old\n";
    {
        AtomicFile f(p);
        f.write("new ");
        CHECK(slurp(p) == "old\n");  // not touched while writing
        f.write("text\n");
        f.commit();
    }
    CHECK(slurp(p) == "new text\n");
    CHECK(entries(dir) == 1);
    {
        AtomicFile f(p);
        f.write("never committed");
    }
    CHECK(slurp(p) == "new text\n");
    CHECK(entries(dir) == 1);  // the temporary is gone
    // Permissions as a plain create would give (not mkstemp's 0600).
    const mode_t mask = ::umask(022);
    ::umask(mask);
    CHECK((fs::status(p).permissions() & fs::perms::all) == static_cast<fs::perms>(0666 & ~mask));
}

TEST_CASE("AtomicFile: devices, folders, symlinks and FIFOs are never replaced") {
    const std::string dev = scratch.full_device();
    const std::string dir = scratch.fresh("not_regular");
    if (!dev.empty()) {
        const std::string expected = dev + ": refusing to replace a device";
        CHECK_THROWS_WITH_AS(AtomicFile{dev}, doctest::Contains(expected.c_str()), std::runtime_error);
        CHECK(fs::is_character_file(dev));
    } else {
        MESSAGE("cannot make a device node here (not root): the device case is not checked");
    }
    CHECK_THROWS_WITH_AS(AtomicFile{dir}, doctest::Contains("refusing to replace a folder"), std::runtime_error);
    const std::string victim = dir + "/victim", link = dir + "/link";
    std::ofstream(victim) << "keep";
    fs::create_symlink(victim, link);
    CHECK_THROWS_WITH_AS(AtomicFile{link}, doctest::Contains("refusing to replace a symbolic link"), std::runtime_error);
    const std::string fifo = dir + "/fifo";
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    CHECK_THROWS_AS(AtomicFile{fifo}, std::runtime_error);
    // Something put at the name while the file was written is not replaced either.
    const std::string late = dir + "/late";
    AtomicFile f(late);
    f.write("x");
    fs::create_directory(late);
    CHECK_THROWS_WITH_AS(f.commit(), doctest::Contains("refusing to replace a folder"), std::runtime_error);
    CHECK(slurp(victim) == "keep");
    CHECK(entries(dir) == 4);  // victim, link, fifo, late: no temporaries left
}

TEST_CASE("AtomicFile: a failed write (file size limit, as a full disk) throws naming the file and leaves nothing") {
    const std::string dir = scratch.fresh("efbig");
    const std::string p = dir + "/big.bin";
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
        std::signal(SIGXFSZ, SIG_IGN);
        rlimit lim{4096, 4096};
        ::setrlimit(RLIMIT_FSIZE, &lim);
        try {
            write_file_atomically(p, std::string(10000, 'x'));
        } catch (const std::runtime_error& e) {
            const std::string m = e.what();
            _exit(m.rfind(p + ": write failed: File too large", 0) == 0 ? 0 : 2);
        }
        _exit(3);
    }
    int st = 0;
    REQUIRE(::waitpid(pid, &st, 0) == pid);
    REQUIRE(WIFEXITED(st));
    CHECK(WEXITSTATUS(st) == 0);
    CHECK(entries(dir) == 0);
}

TEST_CASE("read_text_file: regular files only, bounded, FIFOs refused without waiting") {
    const std::string dir = scratch.fresh("text");
    const std::string p = dir + "/a.txt";
    std::ofstream(p) << "one\ntwo\n";
    CHECK(read_text_file(p, "the file") == "one\ntwo\n");
    CHECK_THROWS_WITH_AS(read_text_file(p, "the file", 4), doctest::Contains("the file is larger than"),
                         std::runtime_error);
    CHECK_THROWS_WITH_AS(read_text_file("/dev/zero", "the options file"),
                         "/dev/zero: the options file is not a regular file", std::runtime_error);
    const std::string fifo = dir + "/fifo";
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    CHECK_THROWS_WITH_AS(read_text_file(fifo, "the list"), doctest::Contains("the list is not a regular file"),
                         std::runtime_error);
    CHECK_THROWS_WITH_AS(read_text_file(dir + "/missing", "the list"), doctest::Contains("cannot open the list"),
                         std::runtime_error);
    CHECK_THROWS_AS(read_text_file(dir, "the list"), std::runtime_error);
    CHECK(kMaxTextFileBytes == size_t(64) << 20);
}

TEST_CASE("outputs over inputs") {
    const std::string dir = scratch.fresh("paths");
    const std::string w = dir + "/w.exot";
    std::ofstream(w) << "w";
    fs::create_symlink(w, dir + "/alias.exot");
    CHECK(same_path(w, dir + "/alias.exot"));
    CHECK(same_path(w, dir + "/./w.exot"));
    CHECK_FALSE(same_path(w, dir + "/other"));
    CHECK_FALSE(same_path("", ""));
    CHECK_THROWS_WITH_AS(refuse_outputs_over_inputs({{"--out", dir + "/alias.exot"}}, {{"--weights", w}}),
                         doctest::Contains("is also the input --weights"), std::invalid_argument);
    CHECK_THROWS_WITH_AS(refuse_outputs_over_inputs({{"--out", dir + "/x"}, {"--json", dir + "/x"}}, {}),
                         doctest::Contains("are the same path"), std::invalid_argument);
    CHECK_NOTHROW(refuse_outputs_over_inputs({{"--out", dir + "/r.tsv"}, {"--visualize", ""}}, {{"--weights", w}}));
}

TEST_CASE("FrameTimeMedian: within its stated precision of the exact median, in fixed memory") {
    std::mt19937 rng(5);
    std::lognormal_distribution<double> dist(std::log(40.0), 0.6);
    FrameTimeMedian m;
    CHECK(m.median_ms() == 0);
    std::vector<double> all;
    for (int i = 0; i < 100001; ++i) {
        const double v = dist(rng);
        all.push_back(v);
        m.add(v);
    }
    std::sort(all.begin(), all.end());
    const double exact = all[all.size() / 2];
    CHECK(m.count() == all.size());
    CHECK(std::abs(m.median_ms() / exact - 1) <= FrameTimeMedian::relative_precision() + 1e-12);
    CHECK(FrameTimeMedian::relative_precision() < 0.005);
    // A single value, tiny and huge values, NaN: no crash, clamped to the ends of the range.
    FrameTimeMedian one;
    one.add(12.5);
    CHECK(std::abs(one.median_ms() / 12.5 - 1) <= FrameTimeMedian::relative_precision());
    FrameTimeMedian odd;
    odd.add(0);
    odd.add(NAN);
    odd.add(1e12);
    CHECK(odd.median_ms() > 0);
    // A million more samples of one value move the median onto it.
    for (int i = 0; i < 1000000; ++i) m.add(33.0);
    CHECK(std::abs(m.median_ms() / 33.0 - 1) <= FrameTimeMedian::relative_precision());
}
