// Degenerate tracking states with the tiny model: boxes collapsing or leaving the frame,
// search crops that are almost all padding, and non-finite network outputs.
//
// Policy for a non-finite output (NaN/Inf in the box, the confidence, or the OOD head's h, g,
// f): the frame is flagged (FrameResult::non_finite) and carries no measurement -- the box
// stays the previous state, the template is not updated and the exit decision is not fed --
// so tracking continues on the next frame as if the bad frame had been dropped.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "tests/support/test_support.h"
#include "tracker/core/box.h"
#include "tracker/core/crop.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/core/image.h"
#include "weights_format/weights_file.h"

using namespace exot;

namespace {

using exot_test::same_box;

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

std::shared_ptr<const ExotWeights> tiny() { return exot_test::tiny_weights(); }
Image demo_frame(int i) { return exot_test::demo_clip_frame(i); }
const Box kInit = exot_test::kDemoClipInit;

// clip_box's promise for a frame at least `margin` wide and high.
void check_inside(const Box& b, int W, int H, double margin = 10) {
    INFO("box " << b.x << "," << b.y << "," << b.w << "," << b.h << " in " << W << "x" << H);
    REQUIRE(std::isfinite(b.x));
    REQUIRE(std::isfinite(b.y));
    REQUIRE(std::isfinite(b.w));
    REQUIRE(std::isfinite(b.h));
    CHECK(b.w >= margin);
    CHECK(b.h >= margin);
    CHECK(b.x >= 0);
    CHECK(b.y >= 0);
    CHECK(b.x <= W - margin);
    CHECK(b.y <= H - margin);
    CHECK(b.x + b.w <= W);
    CHECK(b.y + b.h <= H);
}

void check_finite_outputs(const FrameResult& r) {
    CHECK_FALSE(r.non_finite);
    for (float p : r.pred) CHECK(std::isfinite(p));
    CHECK(std::isfinite(r.conf));
    CHECK(std::isfinite(r.score));
    CHECK(std::isfinite(r.score_perturbed));
    CHECK(std::isfinite(r.score_avg));
}

}  // namespace

TEST_CASE("clip_box keeps any box valid: borders, outside, collapsed, non-finite") {
    const int W = 320, H = 240;
    const double v[] = {-1e300, -1e6, -500, -10, -1e-9, 0, 0.5, 5, 9.99, 10, 160, 229.5, 230, 239, 240, 310, 319.99,
                        320, 321, 1e6, 1e300, kInf, -kInf, kNaN};
    const double s[] = {-1e9, -50, -1, 0, 1e-12, 0.5, 9, 10, 11, 100, 320, 1e9, kInf, kNaN};
    int n = 0;
    for (double x : v)
        for (double w : s) {
            const double y = v[(n * 7) % (sizeof v / sizeof v[0])];
            const double h = s[(n * 5) % (sizeof s / sizeof s[0])];
            ++n;
            check_inside(clip_box(Box{x, y, w, h}, H, W), W, H);
        }
    CHECK(n > 300);
    // Box fully right of and below the frame: pinned into its bottom-right corner.
    const Box c = clip_box(Box{1000, 1000, 50, 50}, H, W);
    CHECK(c.x == W - 10);
    CHECK(c.y == H - 10);
    CHECK(c.w == 10);
    CHECK(c.h == 10);
    // Frames narrower than the margin: still finite with w, h >= margin.
    for (int tiny_side : {1, 3, 9}) {
        const Box t = clip_box(Box{kNaN, 5, 100, kInf}, tiny_side, tiny_side);
        CHECK(std::isfinite(t.x + t.y + t.w + t.h));
        CHECK(t.w >= 10);
        CHECK(t.h >= 10);
    }
}

TEST_CASE("a collapsing or inverted predicted box maps back to a valid box") {
    const Box state{300, 220, 30, 30};  // near the bottom-right corner
    const float preds[][4] = {{0.5f, 0.5f, 0.f, 0.f},     {0.5f, 0.5f, -0.2f, -0.3f}, {0.f, 0.f, 0.f, 0.f},
                              {1.f, 1.f, 1.f, 1.f},       {0.99f, 0.01f, 1e-7f, 2.f}, {-3.f, 4.f, 0.5f, -9.f},
                              {3e38f, -3e38f, 3e38f, 1.f}};  // float overflow -> inf in map_box_back
    for (const auto& p : preds) {
        const Box m = map_box_back(p, state, 320.0 / 150.0, 320);
        check_inside(clip_box(m, 240, 320), 320, 240);
    }
}

TEST_CASE("track_from states at the border and outside the frame stay valid") {
    TrackingLoop t(tiny());
    const Image f0 = demo_frame(0), f1 = demo_frame(1);
    t.initialize(f0, kInit);
    const Box states[] = {
        {0, 0, 10, 10},           {310, 230, 10, 10},      {-9, -9, 10, 10},        {319, 239, 1, 1},
        {-500, -500, 20, 20},     {2000, 100, 30, 30},     {100, -3000, 40, 40},    {5000, 5000, 8, 8},
        {300, 220, 400, 400},     {-380, -380, 400, 400},  {0, 0, 0.01, 0.01},      {0, 0, 320, 240},
        {-1e5, -1e5, 1e3, 1e3},   {150, 100, 0.5, 2000},
    };
    for (const Box& s : states) {
        INFO("state " << s.x << "," << s.y << "," << s.w << "," << s.h);
        const FrameResult r = t.track_from(f1, s, false);
        check_finite_outputs(r);
        check_inside(r.box, f1.width, f1.height);
        CHECK(same_box(t.state(), r.box));
    }
}

TEST_CASE("a search crop that is almost all padding") {
    const Image f = demo_frame(3);
    // Near a corner with a large box: the 5x context window reaches far outside the frame.
    const Crop c = sample_target(f, Box{310, 230, 400, 400}, 5.0, 320);
    size_t pad = 0;
    for (uint8_t m : c.mask) pad += m;
    const double frac = double(pad) / double(c.mask.size());
    CHECK(frac > 0.95);
    CHECK(frac < 1.0);
    // No frame pixel at all: all padding, all black.
    const Crop none = sample_target(f, Box{-5000, -5000, 20, 20}, 5.0, 320);
    for (uint8_t m : none.mask) REQUIRE(m == 1);
    for (uint8_t p : none.rgb) REQUIRE(p == 0);

    TrackingLoop t(tiny());
    t.initialize(demo_frame(0), kInit);
    for (const Box& s : {Box{310, 230, 400, 400}, Box{-390, -390, 400, 400}, Box{-5000, -5000, 20, 20}}) {
        const FrameResult r = t.track_from(f, s, true);  // also refresh the template from there
        check_finite_outputs(r);
        check_inside(r.box, f.width, f.height);
        CHECK(r.template_updated);
    }
    // And ordinary tracking continues from whatever that left.
    for (int i = 4; i < 12; ++i) {
        const FrameResult r = t.track(demo_frame(i));
        check_finite_outputs(r);
        check_inside(r.box, 320, 240);
    }
}

TEST_CASE("tiny frames and a blank frame") {
    TrackingLoop t(tiny());
    Image one;
    one.width = one.height = 1;
    one.rgb = {200, 100, 50};
    t.initialize(one, Box{0, 0, 1, 1});
    for (int i = 0; i < 3; ++i) {
        const FrameResult r = t.track(one);
        check_finite_outputs(r);
        CHECK(r.box.w >= 10);  // the 10 px margin exceeds the frame; still a usable state
    }
    Image black;
    black.width = 320;
    black.height = 240;
    black.rgb.assign(320 * 240 * 3, 0);
    t.initialize(demo_frame(0), kInit);
    for (int i = 0; i < 3; ++i) {
        const FrameResult r = t.track(black);
        check_finite_outputs(r);
        check_inside(r.box, 320, 240);
    }
}

TEST_CASE("invalid states are refused and leave the tracker unchanged") {
    TrackingLoop t(tiny());
    const Image f0 = demo_frame(0), f1 = demo_frame(1);
    CHECK_THROWS_AS(t.track(f1), std::logic_error);  // before initialize
    CHECK_THROWS_AS(t.initialize(f0, Box{kNaN, 0, 10, 10}), std::invalid_argument);
    CHECK_THROWS_AS(t.initialize(f0, Box{0, 0, 0, 10}), std::invalid_argument);
    CHECK_THROWS_AS(t.initialize(f0, Box{400, 0, 10, 10}), std::invalid_argument);
    CHECK_THROWS_AS(t.initialize(Image(), kInit), std::invalid_argument);
    CHECK_FALSE(t.initialized());
    t.initialize(f0, kInit);
    const FrameResult r1 = t.track(f1);
    const Box before = t.state();
    const int id = t.frame_id();
    for (const Box& bad : {Box{kNaN, 0, 10, 10}, Box{0, 0, -1, 10}, Box{0, 0, 10, kInf}, Box{0, 0, 1e6, 1e6}})
        CHECK_THROWS_AS(t.track_from(f1, bad, false), std::invalid_argument);
    CHECK_THROWS_AS(t.track(Image()), std::invalid_argument);
    CHECK(same_box(t.state(), before));
    CHECK(t.frame_id() == id);
    (void)r1;
}

TEST_CASE("NaN and Inf in the network's inputs never reach the box") {
    // The ReLUs (max(x, 0)) map NaN to 0, so a poisoned input gives a finite -- if
    // meaningless -- output; whatever comes out, the box must stay valid.
    const Image f0 = demo_frame(0), f1 = demo_frame(1);
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    for (int mode = 0; mode < 6; ++mode) {
        INFO("mode " << mode);
        TrackingLoop t(tiny());
        t.initialize(f0, kInit);
        TrackingLoop::TestHooks hooks;
        hooks.pre_search = [&](ExotNetwork& n) {
            const ExotConfig& c = n.config();
            const size_t pixels = size_t(c.search_size) * c.search_size * 3;
            const size_t search_pos = size_t(2 * n.template_tokens()) * c.hidden_dim;
            switch (mode) {
                case 0: n.search_input()[pixels / 2 + 7] = nan; break;
                case 1: n.search_input()[100] = -inf; break;
                case 2: for (size_t i = 0; i < pixels; ++i) n.search_input()[i] = nan; break;
                case 3: for (size_t i = 0; i < pixels; ++i) n.search_input()[i] = i % 2 ? 3e38f : -3e38f; break;
                case 4: n.sequence_pos()[search_pos + 5] = nan; break;
                case 5: for (int i = 0; i < n.sequence_length(); ++i) n.sequence_mask()[i] = 1; break;
            }
        };
        t.set_test_hooks(hooks);
        const FrameResult r = t.track(f1);
        if (!r.non_finite) {
            for (float p : r.pred) CHECK(std::isfinite(p));
            CHECK(std::isfinite(r.score_avg));
            check_inside(r.box, f1.width, f1.height);
        } else {
            CHECK(same_box(r.box, kInit));
        }
        CHECK(same_box(t.state(), r.box));
    }
}

TEST_CASE("a non-finite box or confidence is flagged, the previous state kept, tracking goes on") {
    const int kBad = 3;  // no template update at frames 3, 4 (interval 10)
    std::vector<Image> frames;
    for (int i = 0; i <= 6; ++i) frames.push_back(demo_frame(i));
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();

    for (int where = 0; where < 4; ++where) {
        for (bool odin : {true, false}) {
            INFO("poison " << where << ", odin " << odin);
            TrackerOptions opt;
            opt.odin = odin;
            TrackingLoop a(tiny(), opt), b(tiny(), opt);
            int frame = 0;
            TrackingLoop::TestHooks hooks;
            hooks.post_search = [&](float* pred, float* logit) {
                if (frame != kBad) return;
                if (where == 0) pred[0] = nan;
                if (where == 1) pred[3] = -inf;
                if (where == 2) *logit = nan;
                if (where == 3) *logit = inf;
            };
            a.set_test_hooks(hooks);
            a.initialize(frames[0], kInit);
            b.initialize(frames[0], kInit);
            FrameResult prev;
            for (frame = 1; frame < kBad; ++frame) {
                prev = a.track(frames[frame]);
                b.track(frames[frame]);
                CHECK_FALSE(prev.non_finite);
            }
            // The poisoned frame: flagged, box = the state the crop was taken around.
            const FrameResult bad = a.track(frames[kBad]);
            CHECK(bad.non_finite);
            CHECK(same_box(bad.box, prev.box));
            CHECK(same_box(bad.crop_state, prev.box));
            CHECK(same_box(a.state(), prev.box));
            CHECK_FALSE(bad.template_updated);
            CHECK(bad.score_avg == prev.score_avg);  // the exit decision was not fed
            CHECK(bad.exit == prev.exit);
            // After it, `a` continues exactly like `b`, which never saw the bad frame.
            for (frame = kBad + 1; frame <= 6; ++frame) {
                const FrameResult ra = a.track(frames[frame]), rb = b.track(frames[frame]);
                CHECK_FALSE(ra.non_finite);
                CHECK(same_box(ra.box, rb.box));
                CHECK(ra.conf == rb.conf);
                CHECK(ra.score_perturbed == rb.score_perturbed);
                CHECK(ra.score_avg == rb.score_avg);
                CHECK(ra.exit == rb.exit);
            }
        }
    }
}

TEST_CASE("a poisoned frame under a forced template update does not touch the template") {
    TrackingLoop a(tiny()), b(tiny());
    bool poison = false;
    TrackingLoop::TestHooks hooks;
    hooks.post_search = [&](float* pred, float*) {
        if (poison) pred[1] = std::numeric_limits<float>::quiet_NaN();
    };
    a.set_test_hooks(hooks);
    const Image f0 = demo_frame(0), f1 = demo_frame(1), f2 = demo_frame(2);
    a.initialize(f0, kInit);
    b.initialize(f0, kInit);
    poison = true;
    const FrameResult bad = a.track_from(f1, kInit, true);
    poison = false;
    CHECK(bad.non_finite);
    CHECK_FALSE(bad.template_updated);
    CHECK(same_box(bad.box, kInit));
    // Same template as the untouched tracker: the next frames agree bit for bit.
    const FrameResult ra = a.track_from(f2, kInit, false), rb = b.track_from(f2, kInit, false);
    CHECK(same_box(ra.box, rb.box));
    CHECK(ra.conf == rb.conf);
    CHECK(ra.score == rb.score);
}

namespace {

struct Edit {
    const char* tensor;
    float scale, add;  // every value v becomes v * scale + add
};

// tiny.exot with some tensors' values edited, checksums fixed: the reader accepts it as long
// as every value stays finite.
std::shared_ptr<const ExotWeights> tiny_with(const std::vector<Edit>& edits) {
    std::vector<uint8_t> b = exot_test::read_bytes(exot_test::testdata_dir() + "/tiny.exot");
    auto u64 = [&](size_t off) { uint64_t v; std::memcpy(&v, b.data() + off, 8); return v; };
    const uint64_t tab = u64(40), n = u64(48), data = u64(56);
    std::string name = "tiny";
    for (const Edit& ed : edits) {
        bool found = false;
        for (uint64_t i = 0; i < n && !found; ++i) {
            const size_t e = tab + 128 * i;
            if (std::string(ed.tensor) != reinterpret_cast<const char*>(b.data() + e)) continue;
            found = true;
            const uint64_t off = data + u64(e + 104), nbytes = u64(e + 112);
            for (uint64_t k = 0; k < nbytes; k += 4) {
                float v;
                std::memcpy(&v, b.data() + off + k, 4);
                v = v * ed.scale + ed.add;
                std::memcpy(b.data() + off + k, &v, 4);
            }
            const uint32_t crc = crc32(b.data() + off, nbytes);
            std::memcpy(b.data() + e + 120, &crc, 4);
        }
        REQUIRE_MESSAGE(found, "no tensor " << ed.tensor);
        name += std::string("+") + ed.tensor;
    }
    const uint32_t tcrc = crc32(b.data() + tab, n * 128);
    std::memcpy(b.data() + 76, &tcrc, 4);
    return ExotWeights::load(std::make_shared<const WeightsFile>(b.data(), b.size(), name));
}

}  // namespace

TEST_CASE("finite weights whose outputs overflow: every frame flagged, the initial state kept") {
    // Each file passes every check of the reader; the overflow happens inside the network,
    // after the last ReLU, so it reaches the outputs.
    const std::vector<std::vector<Edit>> cases = {
        {{"odin_cls.g.0.bias", 1, -1e30f}},          // g = sigmoid(-1e30) = 0: f = h / g is +-Inf
        {{"odin_cls.h.weight", 3e38f, 0}},           // h overflows
        {{"box_head.conv5_tl.weight", 3e38f, 0}},    // corner scores Inf: softmax NaN
        {{"cls_head.layers.1.bias", 1, 1e3f}, {"cls_head.layers.2.weight", 3e38f, 0}},  // logit overflows
    };
    const Image f0 = demo_frame(0);
    for (const auto& edits : cases) {
        INFO(std::string(edits.back().tensor));
        TrackingLoop t(tiny_with(edits));
        t.initialize(f0, kInit);
        for (int i = 1; i <= 3; ++i) {
            const FrameResult r = t.track(demo_frame(i));
            CHECK(r.non_finite);
            CHECK(same_box(r.box, kInit));
            CHECK_FALSE(r.exit);
            CHECK(r.score_avg == 0);  // nothing fed to the moving average
        }
        CHECK(same_box(t.state(), kInit));
    }
}
