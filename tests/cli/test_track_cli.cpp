// `exot track` end to end with the tiny model on data/demo_clip: --jsonl (only JSON on stdout,
// parseable, equal to results.tsv), --visualize to a folder and to a video, a video file as
// input, and the errors a user meets (corrupt frame, empty folder, missing camera, bad usage).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#if EXOT_TEST_VIDEOIO
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#endif

#include "engine/cpu_features.h"
#include "tests/support/cli_runner.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/test_support.h"
#include "tracker/io/frame_folder.h"
#include "tracker/io/image_codec.h"

namespace fs = std::filesystem;

namespace {

using namespace exot_test;

const ScratchDir scratch("track_cli");

std::string track_cmd(const std::string& args) {
    return quoted(exot_test::exot_bin()) + " track --weights " + quoted(tiny_weights_path()) + " --threads 1 " + args;
}

// Runs `cmd` with stdout and stderr kept apart.
int run_split(const std::string& cmd, std::string* out, std::string* err) {
    fs::create_directories(scratch.path());
    const std::string err_file = scratch.path() + "/stderr.txt";
    const int rc = exot_test::run("(" + cmd + " 2>" + quoted(err_file) + ")", out);
    std::ifstream f(err_file);
    std::stringstream ss;
    ss << f.rdbuf();
    *err = ss.str();
    return rc;
}

std::vector<std::string> lines(const std::string& s) {
    std::vector<std::string> v;
    std::istringstream in(s);
    for (std::string l; std::getline(in, l);) v.push_back(l);
    return v;
}

// The frame records of --jsonl output (event records have an "event" key).
std::vector<std::string> frame_lines(const std::string& s) {
    std::vector<std::string> v;
    for (const std::string& l : lines(s))
        if (l.find("\"event\"") == std::string::npos) v.push_back(l);
    return v;
}

}  // namespace

TEST_CASE("--jsonl prints only JSON lines, one per frame, matching results.tsv") {
    REQUIRE(exot_test::file_exists(tiny_weights_path()));
    const std::string tsv = scratch.path() + "/jsonl.tsv";
    std::string out, err;
    const int rc = run_split(
        track_cmd("--frames " + quoted(demo_clip_dir()) + " --max-frames 12 --jsonl --out " + quoted(tsv)), &out, &err);
    INFO(err);
    REQUIRE(rc == 0);
    const std::vector<std::string> js = frame_lines(out);
    REQUIRE(js.size() == 12);
    CHECK(contains(lines(out).back(), "{\"event\":\"end\",\"reason\":\"max-frames\",\"frames\":12,"));
    for (const auto& l : js) {
        REQUIRE(l.front() == '{');
        REQUIRE(l.back() == '}');
    }
    CHECK(contains(err, "tracked 12 frames"));
    CHECK(contains(err, "source: folder"));

    // A real JSON parser checks every line and compares with the table, column by column.
    const std::string check = scratch.path() + "/check_jsonl.py";
    std::ofstream(check) << R"(import json, sys
rows = [l.rstrip('\n').split('\t') for l in open(sys.argv[2])]
head, rows = rows[0], rows[1:]
objs = [json.loads(l) for l in open(sys.argv[1])]
keys = {'frame', 'name', 'state', 'frames_since_measured', 'box', 'conf', 'score', 'score_perturbed', 'score_avg',
        'exit', 'non_finite', 'width', 'height', 't_capture', 't_done', 't_done_wall', 'ms', 'ms_read', 'ms_network',
        'center_offset_x', 'center_offset_y'}
objs = [o for o in objs if 'event' not in o]
assert len(objs) == len(rows), (len(objs), len(rows))
for i, (o, r) in enumerate(zip(objs, rows)):
    assert set(o) == keys, set(o) ^ keys
    t = dict(zip(head, r))
    assert o['frame'] == i == int(t['frame'])
    assert o['name'] == 'frame_%04d.png' % i, o['name']
    for k in 'xywh':
        assert o['box'][k] == float(t[k]), (i, k)
    for k in ('conf', 'score', 'score_perturbed', 'score_avg'):
        if i == 0:
            assert o[k] is None and t[k] == 'nan', (k, o[k], t[k])  # the init frame is not scored
        else:
            assert o[k] == float(t[k]), (i, k)
    assert o['exit'] == (t['exit'] == '1')
    assert o['state'] == t['state'] and o['frames_since_measured'] == int(t['frames_since_measured'])
    assert (o['width'], o['height']) == (320, 240)
    assert o['t_capture'] <= o['t_done'] and o['t_done_wall'] > 1.7e9
    assert abs(o['ms'] - (o['ms_read'] + o['ms_network'])) < 0.01 + 0.01 * o['ms']
    b = o['box']
    if o['state'] == 'tracking':
        assert abs(o['center_offset_x'] - (b['x'] + b['w'] / 2 - 160)) < 1e-9
        assert abs(o['center_offset_y'] - (b['y'] + b['h'] / 2 - 120)) < 1e-9
    else:
        assert o['center_offset_x'] is None and o['center_offset_y'] is None
print('ok', len(objs))
)";
    fs::create_directories(scratch.path());
    std::ofstream(scratch.path() + "/jsonl.txt") << out;
    std::string py;
    const int prc = exot_test::run(
        quoted(EXOT_PYTHON) + " " + quoted(check) + " " + quoted(scratch.path() + "/jsonl.txt") + " " + quoted(tsv),
        &py);
    INFO(py);
    CHECK(prc == 0);
    CHECK(contains(py, "ok 12"));
}

TEST_CASE("--visualize writes annotated PNG frames and the exit plot with ground truth") {
    const std::string vis = scratch.path() + "/vis";
    std::string out, err;
    const int rc = run_split(
        track_cmd("--frames " + quoted(demo_clip_dir()) + " --max-frames 6 --visualize " + quoted(vis) + " --quiet"),
        &out, &err);
    INFO(out << err);
    REQUIRE(rc == 0);
    CHECK(contains(out, "exit plot " + vis + "/exit_plot.png"));
    for (int i = 0; i < 6; ++i) {
        char name[32];
        std::snprintf(name, sizeof name, "/frame_%06d.png", i);
        REQUIRE(exot_test::file_exists(vis + name));
    }
    CHECK_FALSE(exot_test::file_exists(vis + "/frame_000006.png"));
    // Frame 0: the initial box from init.txt (32,102,56,56) drawn in green.
    const exot::Image f0 = exot::load_image(vis + "/frame_000000.png");
    const uint8_t* edge = f0.row(130) + 3 * 32;
    CHECK(edge[0] == 40);
    CHECK(edge[1] == 220);
    CHECK(edge[2] == 60);
    const exot::Image plot = exot::load_image(vis + "/exit_plot.png");
    CHECK(plot.width == 800);
    int truth_px = 0;  // demo_clip has groundtruth.txt: the in-view band is drawn
    for (size_t i = 0; i + 2 < plot.rgb.size(); i += 3)
        truth_px += plot.rgb[i] == 40 && plot.rgb[i + 1] == 160 && plot.rgb[i + 2] == 60;
    CHECK(truth_px > 100);
}

#if EXOT_TEST_VIDEOIO
TEST_CASE("a video file as input, and --visualize to a video") {
    fs::create_directories(scratch.path());
    const std::string video = scratch.path() + "/clip.avi";
    const std::vector<std::string> frames = exot::list_frames(demo_clip_dir());
    {
        cv::VideoWriter vw(video, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 20, cv::Size(320, 240), true);
        REQUIRE(vw.isOpened());
        for (int i = 0; i < 8; ++i) {
            const exot::Image im = exot::load_image(frames[size_t(i)]);
            cv::Mat bgr(im.height, im.width, CV_8UC3);
            for (int y = 0; y < im.height; ++y)
                for (int x = 0; x < im.width; ++x)
                    for (int c = 0; c < 3; ++c) bgr.at<cv::Vec3b>(y, x)[c] = im.row(y)[3 * x + 2 - c];
            vw.write(bgr);
        }
    }
    const std::string annotated = scratch.path() + "/annotated.mp4";
    std::string out, err;
    int rc = run_split(
        track_cmd("--frames " + quoted(video) + " --init 32,102,56,56 --jsonl --visualize " + quoted(annotated)), &out,
        &err);
    INFO(err);
    REQUIRE(rc == 0);
    CHECK(frame_lines(out).size() == 8);
    CHECK(contains(frame_lines(out)[3], "\"name\":\"clip.avi#3\""));
    CHECK(contains(err, "source: video"));
    cv::VideoCapture cap(annotated, cv::CAP_FFMPEG);
    REQUIRE(cap.isOpened());
    int n = 0;
    for (cv::Mat m; cap.read(m);) ++n;
    CHECK(n == 8);
    CHECK(exot_test::file_exists(scratch.path() + "/annotated_exit_plot.png"));

    // A video has no init.txt beside it.
    rc = run_split(track_cmd("--frames " + quoted(video) + " --jsonl"), &out, &err);
    CHECK(rc == 2);
    CHECK(contains(err, "--init x,y,w,h is required for a video or a camera"));
}
#endif

TEST_CASE("a corrupt frame stops the run naming it; what came before is kept") {
    const std::string dir = scratch.path() + "/corrupt";
    fs::create_directories(dir);
    const std::vector<std::string> frames = exot::list_frames(demo_clip_dir());
    for (int i = 0; i < 3; ++i) fs::copy_file(frames[size_t(i)], dir + "/" + fs::path(frames[size_t(i)]).filename().string());
    std::ofstream(dir + "/frame_0003.png") << "truncated";
    fs::copy_file(demo_clip_dir() + "/init.txt", dir + "/init.txt");
    const std::string tsv = scratch.path() + "/corrupt.tsv";
    std::string out, err;
    const int rc = run_split(track_cmd("--frames " + quoted(dir) + " --out " + quoted(tsv) + " --quiet"), &out, &err);
    CHECK(rc == 1);
    CHECK(contains(err, "frame_0003.png: cannot decode image"));
    std::ifstream f(tsv);
    int rows = 0;
    for (std::string l; std::getline(f, l);) ++rows;
    CHECK(rows == 1 + 3);
}

TEST_CASE("clear errors: empty folder, missing camera, bad usage") {
    const std::string empty = scratch.path() + "/empty";
    fs::create_directories(empty);
    std::string out, err;
    CHECK(run_split(track_cmd("--frames " + quoted(empty) + " --init 1,1,5,5 --jsonl"), &out, &err) == 1);
    CHECK(contains(err, "no PNG or JPEG frames"));
    // The --jsonl reader learns why the stream ended: one error record.
    CHECK(lines(out).size() == 1);
    CHECK(contains(out, "{\"event\":\"error\",\"message\":"));
    CHECK(contains(out, "no PNG or JPEG frames"));

    CHECK(run_split(track_cmd("--camera 97 --init 1,1,5,5 --jsonl"), &out, &err) == 1);
    CHECK(contains(err, "camera 97"));
    CHECK(contains(err, "/dev/video97"));
    CHECK(contains(out, "{\"event\":\"error\""));

    CHECK(run_split(track_cmd("--frames " + quoted(demo_clip_dir())), &out, &err) == 2);
    CHECK(contains(err, "nothing to write"));
    CHECK(run_split(track_cmd("--frames " + quoted(demo_clip_dir()) + " --camera 0 --jsonl"), &out, &err) == 2);
    CHECK(contains(err, "exactly one of --frames"));
    CHECK(run_split(track_cmd("--jsonl"), &out, &err) == 2);
    CHECK(run_split(track_cmd("--frames " + quoted(demo_clip_dir()) + " --jsonl --max-frames 0"), &out, &err) == 2);
    CHECK(run_split(track_cmd("--frames " + quoted(scratch.path() + "/nothing_here") + " --jsonl --init 1,1,5,5"), &out,
                    &err) == 1);
    CHECK(contains(err, "no such folder or video file"));
}

TEST_CASE("--precision: bf16 never falls back silently; a bad value is a usage error") {
    std::string out, err;
    CHECK(run_split(track_cmd("--frames " + quoted(demo_clip_dir()) + " --jsonl --max-frames 2 --precision fp16"), &out,
                    &err) == 2);
    CHECK(contains(err, "--precision must be fp32, bf16, fp32-fast, bf16-fast or int8"));
    // With the ISA limited to AVX2 the bf16 kernels are unavailable on every CPU: an error naming why.
    CHECK(run_split("EXOT_ISA=avx2 " +
                        track_cmd("--frames " + quoted(demo_clip_dir()) + " --jsonl --max-frames 2 --precision bf16"),
                    &out, &err) == 1);
    CHECK(contains(err, "precision bf16 needs"));
    CHECK(contains(out, "{\"event\":\"error\""));
    if (exot::bf16_available()) {
        CHECK(run_split(track_cmd("--frames " + quoted(demo_clip_dir()) + " --jsonl --max-frames 3 --precision bf16"),
                        &out, &err) == 0);
        CHECK(frame_lines(out).size() == 3);
        CHECK(contains(err, "bf16"));
    } else {
        MESSAGE("skipped the bf16 run: this CPU has no AVX512_BF16");
    }
}

TEST_CASE("--precision int8 tracks; at the avx512 level without AVX512_VNNI it is an error naming both") {
    std::string out, err;
    if (exot::isa_supported(exot::Isa::Avx512) && !exot::cpu_features().avx512_vnni) {
        CHECK(run_split(track_cmd("--frames " + quoted(demo_clip_dir()) + " --jsonl --max-frames 2 --precision int8"),
                        &out, &err) == 1);
        CHECK(contains(err, "precision int8 at isa avx512 needs AVX512_VNNI"));
        CHECK(contains(out, "{\"event\":\"error\""));
    }
    // AVX2 (or the portable kernel) always runs int8.
    const std::string isa = exot::isa_supported(exot::Isa::Avx2) ? "avx2" : "scalar";
    CHECK(run_split("EXOT_ISA=" + isa + " " +
                        track_cmd("--frames " + quoted(demo_clip_dir()) + " --jsonl --max-frames 3 --precision int8"),
                    &out, &err) == 0);
    CHECK(frame_lines(out).size() == 3);
    CHECK(contains(err, "int8"));
}
