// The public API (exot/exot.h) on the tiny model: the same results as the internal
// tracker, from every pixel format and padded rows; several Trackers sharing one Model, in
// turn and from concurrent threads; options; and the errors it promises.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <typeinfo>
#include <thread>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "tests/support/test_support.h"
#include <exot/exot.h>
#include "tracker/core/tracking_loop.h"
#include "tracker/io/frame_folder.h"
#include "tracker/io/image_codec.h"

namespace api = exot::api;

namespace {

constexpr int kFrames = 8;
const api::Box kInit{32, 102, 56, 56};  // data/demo_clip/init.txt

std::string tiny() { return exot_test::tiny_weights_path(); }

const std::vector<api::Image>& clip() {
    static const std::vector<api::Image> frames = [] {
        std::vector<api::Image> v;
        const auto paths = exot::list_frames(exot_test::demo_clip_dir());
        for (int i = 0; i < kFrames; ++i) v.push_back(api::load_image(paths[size_t(i)]));
        return v;
    }();
    return frames;
}

// The internal tracker's results on the clip: what the API must reproduce.
const std::vector<exot::FrameResult>& reference() {
    static const std::vector<exot::FrameResult> ref = [] {
        std::vector<exot::FrameResult> v;
        exot::TrackingLoop t(exot::ExotWeights::load(tiny()));
        auto internal = [](const api::Image& im) {
            exot::Image out;
            out.width = im.width;
            out.height = im.height;
            out.rgb = im.rgb;
            return out;
        };
        t.initialize(internal(clip()[0]), exot::Box{kInit.x, kInit.y, kInit.w, kInit.h});
        for (int i = 1; i < kFrames; ++i) v.push_back(t.track(internal(clip()[size_t(i)])));
        return v;
    }();
    return ref;
}

void check_same(const api::TrackOutput& o, const exot::FrameResult& r, int w, int h) {
    CHECK(o.frame == r.frame);
    CHECK(o.box.x == r.box.x);
    CHECK(o.box.y == r.box.y);
    CHECK(o.box.w == r.box.w);
    CHECK(o.box.h == r.box.h);
    CHECK(o.conf == r.conf);
    CHECK(o.score == r.score);
    CHECK(o.score_perturbed == r.score_perturbed);
    CHECK(o.score_avg == r.score_avg);
    CHECK(o.exit == r.exit);
    CHECK(o.non_finite == r.non_finite);
    CHECK(static_cast<int>(o.state) == static_cast<int>(r.state));
    CHECK(o.frames_since_measured == r.frames_since_measured);
    if (o.state == api::TrackState::Tracking) {
        CHECK(o.center_offset_x == doctest::Approx(r.box.x + r.box.w / 2 - w / 2.0));
        CHECK(o.center_offset_y == doctest::Approx(r.box.y + r.box.h / 2 - h / 2.0));
    } else {
        CHECK(std::isnan(o.center_offset_x));
        CHECK(std::isnan(o.center_offset_y));
    }
    CHECK(o.ms > 0);
}

// The clip's frame `i` re-laid out in `fmt` with `pad` spare bytes per row.
struct Converted {
    std::vector<uint8_t> bytes;
    api::FrameView view;
};
Converted convert(const api::Image& im, api::PixelFormat fmt, size_t pad) {
    const int bpp = fmt == api::PixelFormat::GRAY8 ? 1 : (fmt == api::PixelFormat::RGB8 || fmt == api::PixelFormat::BGR8) ? 3 : 4;
    const bool bgr = fmt == api::PixelFormat::BGR8 || fmt == api::PixelFormat::BGRA8;
    Converted c;
    const size_t stride = size_t(im.width) * bpp + pad;
    c.bytes.assign(stride * im.height, 0xAB);
    for (int y = 0; y < im.height; ++y)
        for (int x = 0; x < im.width; ++x) {
            const uint8_t* s = im.rgb.data() + (size_t(y) * im.width + x) * 3;
            uint8_t* d = c.bytes.data() + y * stride + size_t(x) * bpp;
            if (bpp == 1) {
                d[0] = s[1];
                continue;
            }
            d[0] = bgr ? s[2] : s[0];
            d[1] = s[1];
            d[2] = bgr ? s[0] : s[2];
            if (bpp == 4) d[3] = 77;
        }
    c.view.data = c.bytes.data();
    c.view.width = im.width;
    c.view.height = im.height;
    c.view.stride = stride;
    c.view.format = fmt;
    return c;
}

}  // namespace

TEST_CASE("Model::load reads the tiny model and reports errors naming the file") {
    REQUIRE(exot_test::file_exists(tiny()));
    const auto model = api::Model::load(tiny());
    REQUIRE(model);
    CHECK(model->exit_aware());
    CHECK(model->search_size() > 0);
    CHECK(model->template_size() > 0);
    CHECK(model->default_exit_window() >= 1);
    CHECK(model->describe().find("exit-aware") != std::string::npos);
    CHECK_FALSE(api::version().empty());

    const std::string missing = exot_test::testdata_dir() + "/no_such_model.exot";
    try {
        api::Model::load(missing);
        FAIL("no error");
    } catch (const std::runtime_error& e) {
        CHECK(std::string(e.what()).find("no_such_model.exot") != std::string::npos);
    }
    const std::string junk = exot_test::testdata_dir() + "/api_junk.exot";
    std::ofstream(junk) << "not a weights file at all";
    CHECK_THROWS_AS(api::Model::load(junk), std::runtime_error);
    std::remove(junk.c_str());
}

TEST_CASE("a Tracker reproduces the internal tracker from every pixel format") {
    api::set_num_threads(1);
    CHECK(api::num_threads() == 1);
    const auto model = api::Model::load(tiny());
    const api::Image& f0 = clip()[0];
    for (api::PixelFormat fmt : {api::PixelFormat::RGB8, api::PixelFormat::BGR8, api::PixelFormat::RGBA8,
                                 api::PixelFormat::BGRA8}) {
        INFO("format " << int(fmt));
        for (size_t pad : {size_t(0), size_t(5)}) {
            api::Tracker t(model);
            const Converted c0 = convert(f0, fmt, pad);
            t.init(c0.view, kInit);
            CHECK(t.initialized());
            for (int i = 1; i < kFrames; ++i) {
                const Converted c = convert(clip()[size_t(i)], fmt, pad);
                check_same(t.track(c.view), reference()[size_t(i - 1)], f0.width, f0.height);
            }
        }
    }
    // Stride 0 means tightly packed.
    api::Tracker t(model);
    api::FrameView v = f0.view();
    v.stride = 0;
    t.init(v, kInit);
    api::FrameView v1 = clip()[1].view();
    v1.stride = 0;
    check_same(t.track(v1), reference()[0], f0.width, f0.height);
    // Grayscale frames track too (different pixels, so only sanity).
    api::Tracker g(model);
    g.init(convert(f0, api::PixelFormat::GRAY8, 3).view, kInit);
    const api::TrackOutput o = g.track(convert(clip()[1], api::PixelFormat::GRAY8, 3).view);
    CHECK(std::isfinite(o.box.x));
    CHECK(o.box.w > 0);
}

TEST_CASE("several Trackers share one Model: interleaved and from concurrent threads") {
    api::set_num_threads(2);
    const auto model = api::Model::load(tiny());
    {
        api::Tracker a(model), b(model);
        a.init(clip()[0].view(), kInit);
        b.init(clip()[0].view(), kInit);
        for (int i = 1; i < kFrames; ++i) {
            const api::TrackOutput oa = a.track(clip()[size_t(i)].view());
            const api::TrackOutput ob = b.track(clip()[size_t(i)].view());
            check_same(oa, reference()[size_t(i - 1)], 320, 240);
            check_same(ob, reference()[size_t(i - 1)], 320, 240);
        }
    }
    std::vector<std::vector<api::TrackOutput>> outs(3);
    std::vector<std::thread> threads;
    for (size_t k = 0; k < outs.size(); ++k)
        threads.emplace_back([&, k] {
            api::Tracker t(model);
            t.init(clip()[0].view(), kInit);
            for (int i = 1; i < kFrames; ++i) outs[k].push_back(t.track(clip()[size_t(i)].view()));
        });
    for (auto& th : threads) th.join();
    for (const auto& o : outs) {
        REQUIRE(o.size() == size_t(kFrames - 1));
        for (int i = 1; i < kFrames; ++i) check_same(o[size_t(i - 1)], reference()[size_t(i - 1)], 320, 240);
    }
    // The model outlives the caller's handle while a Tracker holds it.
    auto moved_model = api::Model::load(tiny());
    api::Tracker keeper(moved_model);
    moved_model.reset();
    keeper.init(clip()[0].view(), kInit);
    check_same(keeper.track(clip()[1].view()), reference()[0], 320, 240);
    // Moving a Tracker keeps its state.
    api::Tracker moved = std::move(keeper);
    check_same(moved.track(clip()[2].view()), reference()[1], 320, 240);
    api::set_num_threads(1);
}

TEST_CASE("options: defaults from the model, overrides, and no ODIN") {
    const auto model = api::Model::load(tiny());
    api::Tracker d(model);
    CHECK(d.epsilon() == doctest::Approx(model->default_epsilon()));
    CHECK(d.exit_window() == model->default_exit_window());
    CHECK(d.exit_threshold() == doctest::Approx(model->default_exit_threshold()));
    api::Options o;
    o.exit_window = 3;
    o.exit_threshold = 100;  // far above any score: every tracked frame exits
    o.odin = false;
    api::Tracker t(model, o);
    CHECK(t.exit_window() == 3);
    CHECK(t.exit_threshold() == 100);
    t.init(clip()[0].view(), kInit);
    for (int i = 1; i < 4; ++i) {
        const api::TrackOutput out = t.track(clip()[size_t(i)].view());
        CHECK(out.exit);
        CHECK(out.score_perturbed == out.score);
    }
}

TEST_CASE("errors: bad frames, bad boxes, track before init, null model") {
    const auto model = api::Model::load(tiny());
    api::Tracker t(model);
    CHECK_THROWS_AS(t.track(clip()[1].view()), std::runtime_error);
    CHECK_FALSE(t.initialized());
    api::FrameView v = clip()[0].view();

    api::FrameView null_data = v;
    null_data.data = nullptr;
    CHECK_THROWS_AS(t.init(null_data, kInit), std::invalid_argument);
    api::FrameView zero = v;
    zero.width = 0;
    CHECK_THROWS_AS(t.init(zero, kInit), std::invalid_argument);
    api::FrameView short_stride = v;
    short_stride.stride = size_t(v.width) * 3 - 1;
    CHECK_THROWS_AS(t.init(short_stride, kInit), std::invalid_argument);
    api::FrameView bad_format = v;
    bad_format.format = static_cast<api::PixelFormat>(42);
    CHECK_THROWS_AS(t.init(bad_format, kInit), std::invalid_argument);

    CHECK_THROWS_AS(t.init(v, api::Box{10, 10, 0, 5}), std::invalid_argument);
    CHECK_THROWS_AS(t.init(v, api::Box{NAN, 10, 5, 5}), std::invalid_argument);
    CHECK_THROWS_AS(t.init(v, api::Box{1000, 1000, 5, 5}), std::invalid_argument);
    CHECK_FALSE(t.initialized());

    t.init(v, kInit);
    CHECK_THROWS_AS(t.track(null_data), std::invalid_argument);
    CHECK(t.track(clip()[1].view()).frame == 1);  // a rejected frame leaves the state alone

    CHECK_THROWS_AS(api::Tracker(nullptr), std::invalid_argument);
    api::Options nan_eps;
    nan_eps.epsilon = NAN;
    CHECK_THROWS_AS(api::Tracker(model, nan_eps), std::invalid_argument);
    CHECK_THROWS_AS(api::set_num_threads(0), std::invalid_argument);
    CHECK_THROWS_AS(api::load_image(exot_test::testdata_dir() + "/missing.png"), std::runtime_error);
}

namespace {

// Loads the tiny model in `p` and tracks the clip: finite boxes and scores on every frame. The
// first frame crops around the same box as fp32, so its OOD score (read from the backbone
// feature) is within `score_tol` of fp32's (relative to max(1, |score|)); later crops follow
// each precision's own boxes.
void track_clip_in(api::Precision p, const char* name, float score_tol) {
    const auto model = api::Model::load(tiny(), p);
    CHECK(model->precision() == p);
    CHECK(model->describe().find(name) != std::string::npos);
    api::Tracker t(model);
    t.init(clip()[0].view(), kInit);
    for (int i = 1; i < kFrames; ++i) {
        const api::TrackOutput o = t.track(clip()[size_t(i)].view());
        CHECK(std::isfinite(o.box.x));
        CHECK(std::isfinite(o.score_perturbed));
        if (i == 1)
            CHECK(std::fabs(o.score - reference()[0].score) <= score_tol * std::max(1.f, std::fabs(reference()[0].score)));
    }
}

}  // namespace

TEST_CASE("Model::load with Precision::BF16: tracks where the CPU has AVX512_BF16, a clear error elsewhere") {
    api::set_num_threads(1);
    CHECK(api::Model::load(tiny())->precision() == api::Precision::FP32);
    if (!exot::bf16_available()) {
        try {
            api::Model::load(tiny(), api::Precision::BF16);
            FAIL("loaded bf16 without AVX512_BF16");
        } catch (const std::runtime_error& e) {
            CHECK(std::string(e.what()).find("precision bf16 needs") != std::string::npos);
        }
        return;
    }
    track_clip_in(api::Precision::BF16, "bf16", 0.02f);
}

TEST_CASE("Model::load with Precision::INT8: tracks at the int8 kernel level, the first frame's score close to fp32") {
    api::set_num_threads(1);
    try {
        exot::require_precision(exot::Precision::INT8);
    } catch (const std::runtime_error& e) {
        try {
            api::Model::load(tiny(), api::Precision::INT8);
            FAIL("loaded int8 where require_precision refuses it");
        } catch (const std::runtime_error& e2) {
            CHECK(std::string(e2.what()).find("precision int8") != std::string::npos);
        }
        MESSAGE("skipped the int8 run: " << e.what());
        return;
    }
    track_clip_in(api::Precision::INT8, "int8", 0.05f);
}

TEST_CASE("robot loop API: state, offsets only when measured, capture time returned, metric offset, size check") {
    auto model = api::Model::load(tiny());
    api::Options opt;
    opt.exit_hold = 1;
    opt.exit_threshold = 1.3;  // inside the clip's score range: tracking, held and exited frames
    opt.exit_window = 3;
    opt.camera.fx = 400;
    opt.camera.fy = 300;
    opt.camera.cx = 150;
    opt.camera.cy = 110;
    opt.camera.depth_m = 0.8;
    api::Tracker t(model, opt);
    t.init(clip()[0].view(), kInit);
    const auto paths = exot::list_frames(exot_test::demo_clip_dir());
    int states[3] = {0, 0, 0}, edges = 0;
    double prev_done = 0;
    for (size_t i = 1; i < paths.size(); ++i) {
        const api::Image im = api::load_image(paths[i]);
        const double t_cap = 1000.0 + static_cast<double>(i);
        const api::TrackOutput o = t.track(im.view(), t_cap);
        INFO("frame " << o.frame);
        ++states[static_cast<int>(o.state)];
        edges += o.exit_event + o.return_event;
        CHECK(o.t_capture == t_cap);
        CHECK(o.t_done > prev_done);
        prev_done = o.t_done;
        CHECK(o.t_done_wall > 1.7e9);
        CHECK(o.ms >= o.ms_network);
        CHECK(o.width == 320);
        CHECK(o.height == 240);
        CHECK(o.has_offset_m);
        CHECK((o.state == api::TrackState::Exited) == o.exit);
        if (o.state == api::TrackState::Tracking) {
            CHECK(o.frames_since_measured == 0);
            CHECK(o.offset_m_x == doctest::Approx((o.box.x + o.box.w / 2 - 150) * 0.8 / 400));
            CHECK(o.offset_m_y == doctest::Approx((o.box.y + o.box.h / 2 - 110) * 0.8 / 300));
            CHECK(std::isfinite(o.center_offset_x));
        } else {
            CHECK(o.frames_since_measured > 0);
            CHECK(std::isnan(o.offset_m_x));
            CHECK(std::isnan(o.center_offset_x));
        }
    }
    MESSAGE("tracking " << states[0] << ", held " << states[1] << ", exited " << states[2] << ", edges " << edges);
    CHECK(states[0] > 0);
    CHECK(states[1] + states[2] > 0);
    CHECK(edges > 0);
    // No capture time given: NaN back.
    CHECK(std::isnan(t.track(clip()[1].view()).t_capture));
    // A frame of another size: std::invalid_argument naming both sizes.
    api::Image small;
    small.width = 100;
    small.height = 80;
    small.rgb.assign(100 * 80 * 3, 7);
    const std::string e = exot_test::error_of<std::invalid_argument>([&] { t.track(small.view()); });
    CHECK(exot_test::contains(e, "frame is 100x80, the tracker was initialised on a 320x240 frame"));
    // Bad options.
    api::Options bad;
    bad.exit_frames_on = 0;
    CHECK_THROWS_AS(api::Tracker(model, bad), std::invalid_argument);
    bad = api::Options();
    bad.camera.fx = 400;
    bad.camera.fy = 400;
    CHECK_THROWS_AS(api::Tracker(model, bad), std::invalid_argument);  // no depth, no scale
    CHECK(std::string(api::track_state_name(api::TrackState::Held)) == "held");
}

TEST_CASE("absurd frame sizes throw std::invalid_argument as the header says, never length_error or bad_alloc") {
    const auto model = api::Model::load(tiny());
    api::Tracker t(model);
    const uint8_t pixel[4] = {0, 0, 0, 0};  // nothing behind it: the sizes must be refused unread
    auto expect_invalid = [&](int w, int h, size_t stride, api::PixelFormat fmt) {
        api::FrameView v;
        v.data = pixel;
        v.width = w;
        v.height = h;
        v.stride = stride;
        v.format = fmt;
        bool invalid = false;
        try {
            t.init(v, api::Box{0, 0, 1, 1});
        } catch (const std::invalid_argument& e) {
            invalid = true;
            CHECK(std::string(e.what()).find("exot::api::Tracker::init: ") == 0);
        } catch (const std::exception& e) {
            FAIL_CHECK("threw " << typeid(e).name() << ": " << e.what());
        }
        CHECK_MESSAGE(invalid, w << "x" << h << " stride " << stride);
    };
    const int big = std::numeric_limits<int>::max();
    expect_invalid(big, big, 0, api::PixelFormat::RGB8);          // 2^62 pixels: size_t overflow territory
    expect_invalid(big, big, 0, api::PixelFormat::BGRA8);
    expect_invalid(100000, 100000, 0, api::PixelFormat::GRAY8);   // 10^10 pixels: 30 GB
    expect_invalid(8193, 8192, 0, api::PixelFormat::RGB8);        // just over 2^26
    expect_invalid(1, big, 0, api::PixelFormat::RGB8);
    expect_invalid(8, 8, std::numeric_limits<size_t>::max() / 2, api::PixelFormat::RGB8);  // rows beyond memory
    CHECK_FALSE(t.initialized());
}
