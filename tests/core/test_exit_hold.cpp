// exit_hold with the tiny model on the demo clip: a frame scored below the exit threshold keeps
// the search state where it was, at the initial box's size, and skips the confidence-rule
// template update; above the threshold the tracker follows its predictions exactly as without
// the hold; a forced update (replay) still happens on a held frame.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>

#include "tests/support/test_support.h"
#include "tracker/core/box.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/core/image.h"

using namespace exot;

namespace {

using exot_test::demo_clip_frame;
using exot_test::same_box;
using exot_test::tiny_weights;
const Box kInit = exot_test::kDemoClipInit;

TrackerOptions with_hold(int hold, double threshold) {
    TrackerOptions o;
    o.exit_hold = hold;
    o.exit_threshold = threshold;
    return o;
}

}  // namespace

TEST_CASE("exit_hold: every frame below an infinite threshold is held at the initial size") {
    TrackingLoop t(tiny_weights(), with_hold(1, std::numeric_limits<double>::infinity()));
    t.initialize(demo_clip_frame(0), kInit);
    Box prev = kInit;
    for (int i = 1; i <= 12; ++i) {
        const Image f = demo_clip_frame(i);
        const FrameResult r = t.track(f);
        CHECK(r.held);
        CHECK_FALSE(r.template_updated);  // frame 10 would update by confidence without the hold
        CHECK(same_box(r.crop_state, prev));
        // centred on the previous state, of the initial size (clip_box may move it inside the frame)
        const Box want = clip_box(Box{prev.x + prev.w / 2 - kInit.w / 2, prev.y + prev.h / 2 - kInit.h / 2, kInit.w, kInit.h},
                                  f.height, f.width, 10.0);
        CHECK(same_box(r.box, want));
        prev = r.box;
    }
}

TEST_CASE("exit_hold: with every score above the threshold, the run equals the run without the hold") {
    const double low = -std::numeric_limits<double>::infinity();
    TrackingLoop a(tiny_weights(), with_hold(1, low)), b(tiny_weights(), with_hold(0, low));
    a.initialize(demo_clip_frame(0), kInit);
    b.initialize(demo_clip_frame(0), kInit);
    int collapsed = 0;
    for (int i = 1; i < 40; ++i) {
        const Image f = demo_clip_frame(i);
        const FrameResult ra = a.track(f), rb = b.track(f);
        // the hold may still fire on a collapsed box; stop comparing once it has
        if (ra.held) {  // only the collapse rule can fire: the same prediction shrank below 1/16
            CHECK(rb.box.w * rb.box.h < kInit.w * kInit.h / 16.0);
            ++collapsed;
            break;
        }
        CHECK_FALSE(rb.held);
        CHECK(same_box(ra.box, rb.box));
        CHECK(ra.score_perturbed == rb.score_perturbed);
        CHECK(ra.template_updated == rb.template_updated);
    }
    MESSAGE("frames until a collapse hold: " << (collapsed ? "reached" : "none in 39"));
}

TEST_CASE("exit_hold: a forced template update still runs on a held frame") {
    TrackingLoop t(tiny_weights(), with_hold(1, std::numeric_limits<double>::infinity()));
    t.initialize(demo_clip_frame(0), kInit);
    const FrameResult r = t.track_from(demo_clip_frame(1), kInit, true);
    CHECK(r.held);
    CHECK(r.template_updated);
}

TEST_CASE("exit_hold: the file's default is off for converted upstream-layout checkpoints") {
    TrackingLoop t(tiny_weights(), with_hold(-1, std::numeric_limits<double>::infinity()));
    t.initialize(demo_clip_frame(0), kInit);
    CHECK_FALSE(t.track(demo_clip_frame(1)).held);
}
