// `exot track` as a robot's controller sees it, with the tiny model: a corrupt frame mid-sequence
// (strict by default for folders, skipped with --skip-bad-frames), the error and end records, a
// reader that goes away (EPIPE with SIGPIPE ignored), SIGTERM / SIGINT ending a folder run
// cleanly, line commands on --control, the metric offset and the timestamps.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/cli_runner.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/test_support.h"
#include "tracker/io/frame_folder.h"
#include "tracker/io/image_codec.h"

namespace fs = std::filesystem;
using namespace exot_test;

namespace {

const ScratchDir scratch("robot_loop_cli");
const std::string kBelt = std::string(EXOT_SOURCE_DIR) + "/data/demo/belt-01-yellow_bowl";

std::string track_cmd(const std::string& args) {
    return quoted(exot_bin()) + " track --weights " + quoted(tiny_weights_path()) + " --threads 1 --quiet " + args;
}

std::string read_text(const std::string& path) {
    std::ifstream f(path);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

std::vector<std::string> lines_of(const std::string& s) {
    std::vector<std::string> v;
    std::istringstream in(s);
    for (std::string l; std::getline(in, l);) v.push_back(l);
    return v;
}

// Runs a shell script; stdout, stderr to files; returns what the script echoes as "rc=N".
struct Run {
    int rc = -1;
    std::string out, err, script_out;
};
Run run_script(const std::string& name, const std::string& body) {
    fs::create_directories(scratch.path());
    const std::string out = scratch.path() + "/" + name + ".out", err = scratch.path() + "/" + name + ".err";
    const std::string script = scratch.path() + "/" + name + ".sh";
    write_text(script, "OUT=" + quoted(out) + "\nERR=" + quoted(err) + "\n" + body);
    Run r;
    exot_test::run("sh " + quoted(script), &r.script_out);
    const size_t p = r.script_out.rfind("rc=");
    if (p != std::string::npos) r.rc = std::stoi(r.script_out.substr(p + 3));
    r.out = read_text(out);
    r.err = read_text(err);
    return r;
}

// The demo clip with frame 20 cut short (a corrupt JPEG/PNG in the middle of the sequence).
std::string clip_with_corrupt_frame() {
    const std::string d = scratch.fresh("corrupt_clip");
    for (const std::string& f : exot::list_frames(demo_clip_dir())) fs::copy_file(f, d + "/" + fs::path(f).filename().string());
    std::vector<uint8_t> bytes = read_bytes(d + "/frame_0020.png");
    bytes.resize(bytes.size() / 3);
    write_bytes(d + "/frame_0020.png", bytes);
    fs::copy_file(demo_clip_dir() + "/init.txt", d + "/init.txt");
    return d;
}

}  // namespace

TEST_CASE("a corrupt frame mid-folder: strict by default with an error record; skipped and reported with --skip-bad-frames") {
    const std::string d = clip_with_corrupt_frame();
    Run strict = run_script("strict", track_cmd("--frames " + quoted(d) + " --jsonl") + " >\"$OUT\" 2>\"$ERR\"; echo rc=$?\n");
    INFO(strict.err);
    CHECK(strict.rc == 1);
    const std::vector<std::string> sl = lines_of(strict.out);
    REQUIRE(sl.size() == 21);  // frames 0..19, then the error
    CHECK(contains(sl.back(), "{\"event\":\"error\",\"message\":\""));
    CHECK(contains(sl.back(), "frame_0020.png"));

    Run skip = run_script("skip", track_cmd("--frames " + quoted(d) + " --jsonl --skip-bad-frames") +
                                      " >\"$OUT\" 2>\"$ERR\"; echo rc=$?\n");
    INFO(skip.err);
    CHECK(skip.rc == 0);
    const std::vector<std::string> kl = lines_of(skip.out);
    size_t frames = 0, errors = 0;
    for (const std::string& l : kl) {
        if (contains(l, "\"event\":\"frame_error\"")) {
            ++errors;
            CHECK(contains(l, "\"name\":\"frame_0020.png\""));
        } else if (!contains(l, "\"event\"")) {
            ++frames;
        }
    }
    CHECK(frames == 39);
    CHECK(errors == 1);
    CHECK(contains(kl.back(), "{\"event\":\"end\",\"reason\":\"end of source\",\"frames\":39,\"tracked\":38,\"dropped\":0,"
                              "\"frame_errors\":1}"));
    CHECK(contains(skip.err, "skipped a frame"));
    CHECK(contains(skip.err, "1 frames skipped as unreadable"));
}

TEST_CASE("with SIGPIPE ignored, a reader that goes away stops the run with a message") {
    REQUIRE(fs::is_directory(kBelt));
    // 150 frames of JSON lines are more than a pipe holds: the writes after head exits must fail.
    Run r = run_script("epipe", "trap '' PIPE\n{ " + track_cmd("--frames " + quoted(kBelt) + " --jsonl") +
                                    " 2>\"$ERR\"; echo rc=$? >\"$OUT\"; } | head -n 3 >/dev/null\ncat \"$OUT\"\n");
    INFO(r.err);
    CHECK(r.rc == 1);
    CHECK(contains(r.err, "stdout: write failed (Broken pipe): the reader of --jsonl has gone; stopping"));
    CHECK_FALSE(contains(r.err, "tracked 150 frames"));
}

TEST_CASE("SIGTERM and SIGINT end a folder run cleanly: summary, end record, complete pictures, exit plot") {
    for (const char* sig : {"TERM", "INT"}) {
        const std::string vis = scratch.fresh(std::string("vis_") + sig);
        Run r = run_script(std::string("signal_") + sig,
                           // $OUT exists before the loop polls it (the background job may not have opened it yet).
                           ": >\"$OUT\"\n" +
                               track_cmd("--frames " + quoted(kBelt) + " --jsonl --visualize " + quoted(vis)) +
                               " >\"$OUT\" 2>\"$ERR\" &\npid=$!\n"
                               "i=0; while [ $i -lt 400 ] && [ \"$(wc -l <\"$OUT\")\" -lt 5 ]; do sleep 0.05; i=$((i+1)); done\n"
                               "kill -" + std::string(sig) + " $pid\nwait $pid\necho rc=$?\n");
        INFO(std::string(sig) << ": " << r.err << " script: " << r.script_out);
        CHECK(r.rc == (std::string(sig) == "TERM" ? 143 : 130));
        const std::vector<std::string> l = lines_of(r.out);
        REQUIRE(!l.empty());
        CHECK(contains(l.back(), "{\"event\":\"end\",\"reason\":\"signal\""));
        CHECK(l.size() < 100);  // it stopped early
        CHECK(contains(r.err, "ended: signal"));
        CHECK(contains(r.err, "exit plot"));
        REQUIRE(file_exists(vis + "/exit_plot.png"));
        CHECK_NOTHROW(exot::load_image(vis + "/exit_plot.png"));
        size_t pictures = 0;
        for (const auto& e : fs::directory_iterator(vis)) {
            CHECK_NOTHROW(exot::load_image(e.path().string()));  // none cut short
            ++pictures;
        }
        CHECK(pictures == l.size());  // a picture per frame record, plus the plot for the end record
    }
}

TEST_CASE("--control: init re-targets on the next frame, a bad command is reported, quit ends the run") {
    const std::string fifo = scratch.path() + "/control.fifo";
    fs::create_directories(scratch.path());
    fs::remove(fifo);
    Run r = run_script("control", "mkfifo " + quoted(fifo) + "\n" +
                                      track_cmd("--frames " + quoted(kBelt) + " --jsonl --control " + quoted(fifo)) +
                                      " >\"$OUT\" 2>\"$ERR\" &\npid=$!\nexec 3>" + quoted(fifo) + "\n"
                                      "echo 'init 300,200,80,60' >&3\necho 'jump' >&3\n"
                                      "i=0; while [ $i -lt 400 ] && ! grep -q '\"frame\":3,' \"$OUT\"; do sleep 0.05; i=$((i+1)); done\n"
                                      "echo quit >&3\nwait $pid\necho rc=$?\n");
    INFO(r.err);
    CHECK(r.rc == 0);
    const std::vector<std::string> l = lines_of(r.out);
    REQUIRE(l.size() > 3);
    size_t init_at = 0;
    for (size_t i = 0; i < l.size(); ++i)
        if (contains(l[i], "{\"event\":\"init\"")) init_at = i;
    REQUIRE(init_at > 0);
    CHECK(contains(l[init_at], "\"box\":{\"x\":300,\"y\":200,\"w\":80,\"h\":60}"));
    // The next frame record is an initialisation frame at that box.
    size_t next = init_at + 1;
    while (next < l.size() && contains(l[next], "\"event\"")) ++next;
    REQUIRE(next < l.size());
    CHECK(contains(l[next], "{\"frame\":0,"));
    CHECK(contains(l[next], "\"box\":{\"x\":300,\"y\":200,\"w\":80,\"h\":60}"));
    CHECK(contains(r.out, "{\"event\":\"control_error\",\"message\":\"unknown command 'jump'"));
    CHECK(contains(l.back(), "{\"event\":\"end\",\"reason\":\"quit\""));
    CHECK(contains(r.err, "--control: 'jump'"));
}

TEST_CASE("--intrinsics with --depth: offset_m on measured frames, null otherwise; timestamps in order") {
    Run r = run_script("metric", track_cmd("--frames " + quoted(demo_clip_dir()) +
                                           " --jsonl --intrinsics 400,400,160,120 --depth 0.5") +
                                     " >\"$OUT\" 2>\"$ERR\"; echo rc=$?\n");
    INFO(r.err);
    REQUIRE(r.rc == 0);
    const std::string check = scratch.path() + "/check_metric.py";
    write_text(check, R"(import json, sys
objs = [json.loads(l) for l in open(sys.argv[1])]
frames = [o for o in objs if 'event' not in o]
assert len(frames) == 40 and objs[-1]['event'] == 'end'
prev = None
for o in frames:
    b = o['box']
    if o['state'] == 'tracking':
        x = (b['x'] + b['w'] / 2 - 160) * 0.5 / 400
        y = (b['y'] + b['h'] / 2 - 120) * 0.5 / 400
        assert abs(o['offset_m']['x'] - x) < 1e-12 and abs(o['offset_m']['y'] - y) < 1e-12, o
    else:
        assert o['offset_m'] is None and o['center_offset_x'] is None, o
    assert o['t_capture'] <= o['t_done'], o
    if prev:
        assert o['t_capture'] >= prev['t_done'] - 1e-6
    prev = o
print('ok', len(frames), sum(o['state'] == 'tracking' for o in frames))
)");
    std::string py;
    CHECK(exot_test::run(quoted(EXOT_PYTHON) + " " + quoted(check) + " " + quoted(scratch.path() + "/metric.out"), &py) == 0);
    INFO(py);
    CHECK(contains(py, "ok 40"));
    std::string out;
    CHECK(exot_test::run(track_cmd("--frames " + quoted(demo_clip_dir()) + " --jsonl --intrinsics 400,400,160,120"), &out) == 2);
    CHECK(contains(out, "exactly one of --depth"));
    CHECK(exot_test::run(track_cmd("--frames " + quoted(demo_clip_dir()) + " --jsonl --depth 1"), &out) == 2);
    CHECK(exot_test::run(track_cmd("--frames " + quoted(demo_clip_dir()) + " --jsonl --intrinsics 0,400,160,120 --depth 1"),
                         &out) == 2);
    CHECK(exot_test::run(track_cmd("--frames " + quoted(demo_clip_dir()) + " --jsonl --camera-size 640x480"), &out) == 2);
}
