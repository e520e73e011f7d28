// The per-frame state a robot acts on (tracking / held / exited, frames_since_measured, the exit
// and return edges), the exit flag's hysteresis, the size check after init and the metric
// offset, on the tiny model and the demo clip.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "tests/support/test_support.h"
#include "tracker/core/exit_decision.h"
#include "tracker/core/metric_offset.h"
#include "tracker/core/tracking_loop.h"

using namespace exot;
using exot_test::contains;
using exot_test::demo_clip_frame;
using exot_test::tiny_weights;

namespace {

// The flag of each step for a sequence of averages fed one per frame (window 1).
std::vector<int> flags(const std::vector<double>& scores, int on, int off) {
    ExitDecision d(1, 0.0, on, off);
    std::vector<int> f;
    for (double s : scores) {
        d.add(s);
        f.push_back(d.exit() ? 1 : 0);
    }
    return f;
}

}  // namespace

TEST_CASE("exit decision: frame by frame by default, hysteresis delays the flag both ways") {
    const std::vector<double> s = {1, -1, 1, -1, -1, -1, 1, 1, -1, 1, 1, 1};
    CHECK(flags(s, 1, 1) == std::vector<int>{0, 1, 0, 1, 1, 1, 0, 0, 1, 0, 0, 0});
    // up after 2 below in a row, down after 2 at or above in a row
    CHECK(flags(s, 2, 2) == std::vector<int>{0, 0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0});
    CHECK(flags(s, 3, 1) == std::vector<int>{0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0});
    CHECK(flags(s, 1, 3) == std::vector<int>{0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0});
    // The threshold itself counts as present (average < threshold exits).
    CHECK(flags({0.0, -0.5, 0.0}, 1, 1) == std::vector<int>{0, 1, 0});
    ExitDecision d(1, 0.0, 2, 2);
    d.add(-1);
    d.add(-1);
    CHECK(d.exit());
    d.reset();
    CHECK_FALSE(d.exit());
}

TEST_CASE("state: tracking frames are measured, held and exited are not; edges at each change of the flag") {
    // A threshold inside the clip's score range gives tracking, held and exited frames.
    for (double phi : {0.8, 1.3, 1.6}) {
        TrackerOptions o;
        o.exit_hold = 1;
        o.exit_threshold = phi;
        o.exit_window = 3;
        TrackingLoop t(tiny_weights(), o);
        const FrameResult init = t.initialize(demo_clip_frame(0), exot_test::kDemoClipInit);
        CHECK(init.state == TrackState::Tracking);
        CHECK(init.frames_since_measured == 0);
        CHECK(init.width == 320);
        bool prev_exit = false;
        int since = 0, edges = 0;
        int counts[3] = {0, 0, 0};
        for (int i = 1; i < 40; ++i) {
            const FrameResult r = t.track(demo_clip_frame(i));
            INFO("phi " << phi << " frame " << i);
            ++counts[static_cast<int>(r.state)];
            if (r.exit) CHECK(r.state == TrackState::Exited);
            else if (r.held || r.non_finite) CHECK(r.state == TrackState::Held);
            else CHECK(r.state == TrackState::Tracking);
            CHECK(r.measured() == (r.state == TrackState::Tracking));
            since = r.measured() ? 0 : since + 1;
            CHECK(r.frames_since_measured == since);
            CHECK(r.exit_event == (r.exit && !prev_exit));
            CHECK(r.return_event == (!r.exit && prev_exit));
            edges += r.exit_event + r.return_event;
            prev_exit = r.exit;
            CHECK(r.width == 320);
            CHECK(r.height == 240);
        }
        MESSAGE("phi " << phi << ": tracking " << counts[0] << ", held " << counts[1] << ", exited " << counts[2]
                       << ", edges " << edges);
        CHECK(counts[0] + counts[1] + counts[2] == 39);
    }
    // Everything below an infinite threshold: held until the average says exit, then exited.
    TrackerOptions o;
    o.exit_hold = 1;
    o.exit_threshold = std::numeric_limits<double>::infinity();
    TrackingLoop t(tiny_weights(), o);
    t.initialize(demo_clip_frame(0), exot_test::kDemoClipInit);
    const FrameResult r1 = t.track(demo_clip_frame(1));
    CHECK(r1.state == TrackState::Exited);
    CHECK(r1.exit_event);
    CHECK(r1.frames_since_measured == 1);
    const FrameResult r2 = t.track(demo_clip_frame(2));
    CHECK_FALSE(r2.exit_event);
    CHECK(r2.frames_since_measured == 2);
}

TEST_CASE("state: hysteresis reaches the tracker through TrackerOptions") {
    TrackerOptions o;
    o.exit_threshold = std::numeric_limits<double>::infinity();
    o.exit_frames_on = 3;
    TrackingLoop t(tiny_weights(), o);
    t.initialize(demo_clip_frame(0), exot_test::kDemoClipInit);
    CHECK_FALSE(t.track(demo_clip_frame(1)).exit);
    CHECK_FALSE(t.track(demo_clip_frame(2)).exit);
    const FrameResult r = t.track(demo_clip_frame(3));
    CHECK(r.exit);
    CHECK(r.exit_event);
}

TEST_CASE("a frame of another size than the initialisation frame is refused, the state unchanged") {
    TrackingLoop t(tiny_weights());
    t.initialize(demo_clip_frame(0), exot_test::kDemoClipInit);
    const Box before = t.state();
    Image small;
    small.width = 160;
    small.height = 120;
    small.rgb.assign(160 * 120 * 3, 100);
    const std::string e = exot_test::error_of<std::invalid_argument>([&] { t.track(small); });
    CHECK(contains(e, "frame is 160x120, the tracker was initialised on a 320x240 frame"));
    CHECK(exot_test::same_box(t.state(), before));
    CHECK(t.frame_id() == 0);
    CHECK(t.track(demo_clip_frame(1)).frame == 1);
    // Initialising again on the new size is the documented way to change it.
    t.initialize(small, Box{10, 10, 30, 30});
    CHECK(t.track(small).frame == 1);
}

TEST_CASE("metric offset: pinhole with a depth, or a plane scale; bad models refused") {
    MetricCamera c;
    c.fx = 800, c.fy = 400, c.cx = 300, c.cy = 200, c.depth_m = 0.6;
    double x = 0, y = 0;
    metric_offset(Box{340, 150, 40, 20}, c, &x, &y);  // centre (360, 160)
    CHECK(x == doctest::Approx(60 * 0.6 / 800));
    CHECK(y == doctest::Approx(-40 * 0.6 / 400));
    c.depth_m = 0;
    c.px_per_mm = 2;
    metric_offset(Box{340, 150, 40, 20}, c, &x, &y);
    CHECK(x == doctest::Approx(0.030));  // 60 px / 2 px/mm = 30 mm
    CHECK(y == doctest::Approx(-0.020));
    CHECK_NOTHROW(check_metric_camera(c));
    MetricCamera bad = c;
    bad.depth_m = 1;  // both
    CHECK_THROWS_AS(check_metric_camera(bad), std::invalid_argument);
    bad = c;
    bad.px_per_mm = 0;  // neither
    CHECK_THROWS_AS(check_metric_camera(bad), std::invalid_argument);
    bad = c;
    bad.fx = -1;
    CHECK_THROWS_AS(check_metric_camera(bad), std::invalid_argument);
    bad = c;
    bad.cy = NAN;
    CHECK_THROWS_AS(check_metric_camera(bad), std::invalid_argument);
}
