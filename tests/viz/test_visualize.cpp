// The visual outputs: PNG writing, the raster primitives and the bitmap font, the exit plot,
// annotated frames, the Visualizer's folder and video outputs, and the JSON-lines format.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#if EXOT_TEST_VIDEOIO
#include <opencv2/videoio.hpp>
#endif

#include "tests/support/scratch_dir.h"
#include "tests/support/test_support.h"
#include "tracker/viz/bitmap_font.h"
#include "tracker/viz/exit_plot.h"
#include "tracker/io/png_writer.h"
#include "tracker/viz/raster.h"
#include "tracker/io/results_json.h"
#include "tracker/io/video_writer.h"
#include "tracker/viz/visualize.h"
#include "tracker/io/image_codec.h"

namespace fs = std::filesystem;

namespace {

const exot_test::ScratchDir scratch("visualize");
using exot_test::contains;

exot::Image blank(int w, int h, uint8_t v = 0) {
    exot::Image im;
    im.width = w;
    im.height = h;
    im.rgb.assign(size_t(w) * h * 3, v);
    return im;
}

const uint8_t* px(const exot::Image& im, int x, int y) { return im.rgb.data() + (size_t(y) * im.width + x) * 3; }
bool is(const exot::Image& im, int x, int y, exot::Rgb c) {
    const uint8_t* p = px(im, x, y);
    return p[0] == c.r && p[1] == c.g && p[2] == c.b;
}
int count_colour(const exot::Image& im, exot::Rgb c) {
    int n = 0;
    for (int y = 0; y < im.height; ++y)
        for (int x = 0; x < im.width; ++x) n += is(im, x, y, c);
    return n;
}

}  // namespace

TEST_CASE("write_png round-trips exactly and names the path on failure") {
    fs::create_directories(scratch.path());
    exot::Image im = blank(17, 9);
    for (size_t i = 0; i < im.rgb.size(); ++i) im.rgb[i] = uint8_t(i * 37 + 11);
    const std::string path = scratch.path() + "/round.png";
    exot::write_png(path, im);
    const exot::Image back = exot::load_image(path);
    CHECK(back.width == 17);
    CHECK(back.height == 9);
    CHECK(back.rgb == im.rgb);
    const std::string bad = scratch.path() + "/no/such/folder/x.png";
    try {
        exot::write_png(bad, im);
        FAIL("no error");
    } catch (const std::runtime_error& e) {
        CHECK(std::string(e.what()).find(bad) != std::string::npos);
    }
    CHECK_THROWS_AS(exot::write_png(path, exot::Image{}), std::invalid_argument);
}

TEST_CASE("draw_box outlines inside the box, clips, and ignores non-finite boxes") {
    const exot::Rgb g{0, 255, 0};
    exot::Image im = blank(20, 16);
    exot::draw_box(im, exot::Box{4, 3, 10, 8}, g, 2);
    CHECK(is(im, 4, 3, g));
    CHECK(is(im, 13, 10, g));   // last pixel inside x + w, y + h
    CHECK(is(im, 5, 6, g));     // left edge, 2 wide
    CHECK_FALSE(is(im, 6, 6, g));  // interior untouched
    CHECK_FALSE(is(im, 14, 3, g));  // outside
    CHECK(count_colour(im, g) == 2 * (10 * 2) + 2 * (4 * 2));
    exot::Image clip = blank(8, 8);
    exot::draw_box(clip, exot::Box{-5, -5, 9, 9}, g, 1);  // partly outside
    CHECK(is(clip, 3, 0, g));
    CHECK(is(clip, 0, 3, g));
    exot::draw_box(clip, exot::Box{1e300, -1e300, 1e300, 5}, g, 3);
    exot::draw_box(clip, exot::Box{NAN, 0, 4, 4}, g, 3);
    exot::draw_line(clip, 0, 0, 1e300, 1e300, g, 1);
    exot::draw_line(clip, NAN, 0, 3, 3, g, 1);
}

TEST_CASE("draw_line reaches both ends") {
    const exot::Rgb c{200, 10, 10};
    exot::Image im = blank(30, 20);
    exot::draw_line(im, 2, 3, 27, 15, c, 1);
    CHECK(is(im, 2, 3, c));
    CHECK(is(im, 27, 15, c));
    const int thin = count_colour(im, c);
    CHECK(thin >= 26);
    exot::Image thick = blank(30, 20);
    exot::draw_line(thick, 2, 3, 27, 15, c, 3);
    CHECK(count_colour(thick, c) > 2 * thin);
}

TEST_CASE("bitmap font: glyphs stay inside their cells, differ, and fall back to '?'") {
    const exot::Rgb w{255, 255, 255};
    auto render = [&](const std::string& s, int scale) {
        exot::Image im = blank(exot::text_width(s, scale) + 4, exot::text_height(scale) + 4);
        exot::draw_text(im, 2, 2, s, w, scale);
        return im;
    };
    const exot::Image exit2 = render("EXIT", 2);
    CHECK(exot::text_width("EXIT", 2) == 4 * 6 * 2);
    CHECK(count_colour(exit2, w) > 0);
    for (int y = 0; y < exit2.height; ++y)
        for (int x = 0; x < exit2.width; ++x)
            if (x < 2 || y < 2 || y >= 2 + 7 * 2) REQUIRE_FALSE(is(exit2, x, y, w));
    CHECK(render("0", 1).rgb != render("O", 1).rgb);
    CHECK(render("8", 1).rgb != render("B", 1).rgb);
    CHECK(render("conf", 1).rgb == render("CONF", 1).rgb);
    CHECK(render("~", 1).rgb == render("?", 1).rgb);
    CHECK(count_colour(render(" ", 3), w) == 0);
    // Every digit is drawn and distinct.
    for (char a = '0'; a <= '9'; ++a)
        for (char b = char(a + 1); b <= '9'; ++b) REQUIRE(render(std::string(1, a), 1).rgb != render(std::string(1, b), 1).rgb);
    exot::Image im = blank(10, 10);
    exot::draw_label(im, 6, 6, "SCORE 1.234", w, exot::Rgb{1, 2, 3}, 2);  // clipped, no crash
    CHECK(is(im, 6, 6, exot::Rgb{1, 2, 3}));
}

TEST_CASE("the exit plot draws the score line, threshold, exit and ground-truth bands") {
    exot::ExitPlotData d;
    for (int i = 1; i <= 60; ++i) {
        d.frame.push_back(i);
        const float avg = i < 30 ? 1.0f : 0.2f;
        d.score_avg.push_back(avg);
        d.score_perturbed.push_back(avg + (i % 2 ? 0.1f : -0.1f));
        d.exit.push_back(i >= 33);
        d.present.push_back(i < 30 ? 1 : 0);
    }
    d.threshold = 0.55;
    const exot::Image plot = exot::render_exit_plot(d, 640, 300);
    CHECK(plot.width == 640);
    CHECK(plot.height == 300);
    CHECK(count_colour(plot, exot::Rgb{20, 70, 200}) > 300);   // the average
    CHECK(count_colour(plot, exot::Rgb{215, 40, 40}) > 200);   // exit band (and legend)
    CHECK(count_colour(plot, exot::Rgb{40, 160, 60}) > 200);   // in view per ground truth
    CHECK(count_colour(plot, exot::Rgb{90, 90, 90}) > 200);    // absent per ground truth
    // No ground truth: no presence band.
    d.present.clear();
    const exot::Image no_gt = exot::render_exit_plot(d);
    CHECK(count_colour(no_gt, exot::Rgb{90, 90, 90}) == 0);
    // Degenerate inputs still render.
    exot::ExitPlotData empty;
    CHECK(exot::render_exit_plot(empty).width == 800);
    exot::ExitPlotData one;
    one.frame = {1};
    one.score_avg = {NAN};
    one.score_perturbed = {INFINITY};
    one.exit = {false};
    CHECK_NOTHROW(exot::render_exit_plot(one));
    one.exit.clear();
    CHECK_THROWS_AS(exot::render_exit_plot(one), std::invalid_argument);
    CHECK_THROWS_AS(exot::render_exit_plot(empty, 50, 50), std::invalid_argument);
}

TEST_CASE("annotated frames: solid green box while measured, dashed 'last seen' when held or exited") {
    exot::FrameResult r;
    r.frame = 5;
    r.box = exot::Box{40, 30, 50, 40};
    exot::Image im = blank(160, 120, 90);
    exot::annotate_frame(im, r, nullptr);
    CHECK(is(im, 40, 50, exot::Rgb{40, 220, 60}));
    CHECK(is(im, 40, 52, exot::Rgb{40, 220, 60}));  // solid
    r.exit = true;
    r.state = exot::TrackState::Exited;
    exot::Image ex = blank(160, 120, 90);
    const exot::Box truth{60, 50, 20, 20};
    exot::annotate_frame(ex, r, &truth, -1.5);
    // Dashes of 4 px from the corner: rows 30-33, 38-41, 46-49 drawn, 50-53 not.
    CHECK(is(ex, 40, 46, exot::Rgb{235, 40, 40}));
    CHECK(is(ex, 40, 51, exot::Rgb{90, 90, 90}));
    // "LAST SEEN" on a black panel just below the box.
    CHECK(is(ex, 40, 71, exot::Rgb{0, 0, 0}));
    exot::Image held = blank(160, 120, 90);
    r.exit = false;
    r.state = exot::TrackState::Held;
    exot::annotate_frame(held, r, nullptr, -1.5);
    CHECK(is(held, 40, 46, exot::Rgb{255, 150, 20}));
    CHECK(is(held, 40, 51, exot::Rgb{90, 90, 90}));
    // The threshold is in the panel: the line is longer with it than without.
    exot::Image no_phi = blank(160, 120, 90), with_phi = blank(160, 120, 90);
    exot::annotate_frame(no_phi, r, nullptr);
    exot::annotate_frame(with_phi, r, nullptr, -1.5);
    CHECK(no_phi.rgb != with_phi.rgb);
    r.exit = true;
    r.state = exot::TrackState::Exited;
    CHECK(is(ex, 60, 60, exot::Rgb{250, 220, 40}));
    CHECK(is(ex, 60, 60, exot::Rgb{250, 220, 40}));
    // The score panel at the top left.
    CHECK(is(ex, 2, 2, exot::Rgb{0, 0, 0}));
}

TEST_CASE("Visualizer writes numbered PNG frames and the exit plot into a folder") {
    const std::string out = scratch.path() + "/vis_folder";
    exot::Visualizer vis(out, 0);
    CHECK_FALSE(vis.to_video());
    exot::FrameResult r;
    const exot::Image frame = blank(64, 48, 128);
    for (int i = 0; i < 4; ++i) {
        r.frame = i;
        r.box = exot::Box{10.0 + i, 10, 20, 20};
        r.score_avg = 1.0f - 0.2f * i;
        r.exit = i == 3;
        const exot::Box gt{10.0 + i, 10, i == 3 ? -1.0 : 20.0, 20};
        vis.add(frame, r, &gt);
    }
    const std::string plot = vis.finish(0.5);
    CHECK(plot == out + "/exit_plot.png");
    for (int i = 0; i < 4; ++i) {
        char name[32];
        std::snprintf(name, sizeof name, "/frame_%06d.png", i);
        const exot::Image back = exot::load_image(out + name);
        CHECK(back.width == 64);
    }
    const exot::Image p = exot::load_image(plot);
    CHECK(p.width == 800);
    CHECK(count_colour(p, exot::Rgb{90, 90, 90}) > 0);  // the absent frame from the ground truth
}

TEST_CASE("Visualizer video output") {
    CHECK(exot::is_video_file_name("a/b.MP4"));
    CHECK(exot::is_video_file_name("x.avi"));
    CHECK_FALSE(exot::is_video_file_name("x.mkv"));
    CHECK_FALSE(exot::is_video_file_name("mp4"));
    fs::create_directories(scratch.path());
    const std::string out = scratch.path() + "/annotated.avi";
#if EXOT_TEST_VIDEOIO
    {
        exot::Visualizer vis(out, 12);
        CHECK(!vis.to_video());  // opens on the first frame
        exot::FrameResult r;
        for (int i = 0; i < 5; ++i) {
            r.frame = i;
            r.box = exot::Box{8, 8, 16, 16};
            vis.add(blank(64, 48, 100), r, nullptr);
        }
        CHECK(vis.to_video());
        CHECK_THROWS_AS(vis.add(blank(32, 32), r, nullptr), std::invalid_argument);
        CHECK(vis.finish(0.5) == scratch.path() + "/annotated_exit_plot.png");
    }
    cv::VideoCapture cap(out, cv::CAP_FFMPEG);
    REQUIRE(cap.isOpened());
    CHECK(int(cap.get(cv::CAP_PROP_FRAME_COUNT)) == 5);
    CHECK(fs::exists(scratch.path() + "/annotated_exit_plot.png"));
    CHECK_THROWS_AS(exot::Visualizer(scratch.path() + "/missing/dir/x.mp4", 10), std::runtime_error);
#else
    try {
        exot::Visualizer vis(out, 12);
        FAIL("no error");
    } catch (const std::runtime_error& e) {
        CHECK(std::string(e.what()).find("dynamic build") != std::string::npos);
    }
#endif
}

TEST_CASE("JSON lines: fields, centre offset, null for non-finite, escaped names") {
    exot::FrameResult r;
    r.frame = 7;
    r.box = exot::Box{10, 20, 30, 40};
    r.conf = 0.5f;
    r.score = NAN;
    r.score_perturbed = 1.25f;
    r.score_avg = 0.75f;
    r.width = 100;
    r.height = 50;
    r.ms = 12.3456;
    exot::FrameRecordContext ctx;
    ctx.t_capture = 100.5;
    ctx.t_done = 100.625;
    ctx.t_done_wall = 1766370000.25;
    ctx.ms_read = 2.5;
    ctx.ms_total = 14.8456;
    const std::string s = exot::format_json_line(r, "a\"b\\c\n.png", ctx);
    CHECK(s ==
          "{\"frame\":7,\"name\":\"a\\\"b\\\\c\\u000a.png\",\"state\":\"tracking\",\"frames_since_measured\":0,"
          "\"box\":{\"x\":10,\"y\":20,\"w\":30,\"h\":40},"
          "\"conf\":0.5,\"score\":null,\"score_perturbed\":1.25,\"score_avg\":0.75,\"exit\":false,"
          "\"non_finite\":false,\"width\":100,\"height\":50,\"t_capture\":100.500000,\"t_done\":100.625000,"
          "\"t_done_wall\":1766370000.250000,\"ms\":14.846,\"ms_read\":2.5,\"ms_network\":12.346,"
          "\"center_offset_x\":-25,\"center_offset_y\":15}");
}

TEST_CASE("JSON lines: no offsets unless measured, metric offset, init frame scores null, shortest digits") {
    exot::FrameResult r;
    r.frame = 3;
    r.box = exot::Box{89.1, 20, 30, 40};
    r.width = 200;
    r.height = 100;
    exot::MetricCamera cam;
    cam.fx = 500, cam.fy = 400, cam.cx = 100, cam.cy = 50, cam.depth_m = 0.5;
    exot::FrameRecordContext ctx;
    ctx.camera = &cam;
    const std::string tracking = exot::format_json_line(r, "f", ctx);
    CHECK(contains(tracking, "\"x\":89.1,"));  // not 89.099999999999994
    // centre (104.1, 40): X = 4.1 * 0.5 / 500, Y = -10 * 0.5 / 400
    CHECK(contains(tracking, "\"center_offset_x\":4.099999999999994"));  // 104.1 - 100 in doubles
    CHECK(contains(tracking, "\"offset_m\":{\"x\":0.004099999999999994,\"y\":-0.0125}"));
    r.state = exot::TrackState::Held;
    r.frames_since_measured = 2;
    const std::string held = exot::format_json_line(r, "f", ctx);
    CHECK(contains(held, "\"state\":\"held\",\"frames_since_measured\":2"));
    CHECK(contains(held, "\"center_offset_x\":null,\"center_offset_y\":null,\"offset_m\":null}"));
    r.state = exot::TrackState::Exited;
    r.exit = true;
    CHECK(contains(exot::format_json_line(r, "f", ctx), "\"state\":\"exited\""));
    exot::FrameResult init;
    init.conf = 1;
    init.width = 200;
    init.height = 100;
    const std::string i = exot::format_json_line(init, "f0", exot::FrameRecordContext{});
    CHECK(contains(i, "\"conf\":null,\"score\":null,\"score_perturbed\":null,\"score_avg\":null"));
    CHECK(contains(i, "\"t_capture\":null"));
    CHECK_FALSE(contains(i, "offset_m"));  // no camera model
}

TEST_CASE("JSON events: exit and return edges, end and error records") {
    exot::FrameResult r;
    r.frame = 5;
    CHECK(exot::format_edge_event(r, "f", {}).empty());
    r.exit_event = true;
    r.score_avg = -2.5f;
    CHECK(exot::format_edge_event(r, "f5", {}) ==
          "{\"event\":\"exit\",\"frame\":5,\"name\":\"f5\",\"t_capture\":null,\"score_avg\":-2.5}");
    r.exit_event = false;
    r.return_event = true;
    CHECK(contains(exot::format_edge_event(r, "f5", {}), "{\"event\":\"return\",\"frame\":5"));
    CHECK(exot::format_event("error", "bad \"x\"") == "{\"event\":\"error\",\"message\":\"bad \\\"x\\\"\"}");
    CHECK(exot::format_event("end", "", "\"frames\":3") == "{\"event\":\"end\",\"frames\":3}");
}
