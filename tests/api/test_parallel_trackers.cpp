// Trackers that run side by side: two Trackers sharing one Model, each on a pool of its own
// (Options.threads = 1), tracked in two threads, give what one Tracker alone gives, bit for bit;
// a Tracker's own pool of 2 threads gives what 1 thread gives (as the process pool does, see
// test_api); replacing the process pool while a Tracker runs on it is safe; and Options.threads
// is checked. Speed is the bench's business (exot bench --trackers 2), not asserted here.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "tests/support/test_support.h"
#include <exot/exot.h>
#include "tracker/api/image_view.h"

namespace api = exot::api;

namespace {

constexpr int kFrames = 12;

std::string tiny() { return exot_test::testdata_dir() + "/tiny.exot"; }

const std::vector<exot::Image>& clip() {
    static const std::vector<exot::Image> frames = [] {
        std::vector<exot::Image> v;
        for (int i = 0; i < kFrames; ++i) v.push_back(exot_test::demo_clip_frame(i));
        return v;
    }();
    return frames;
}


api::Options with_threads(int threads) {
    api::Options o;
    o.threads = threads;
    return o;
}

// One Tracker over the clip, initialised on its first frame.
std::vector<api::TrackOutput> track_clip(const std::shared_ptr<const api::Model>& model, const api::Options& o) {
    const exot::Box& b = exot_test::kDemoClipInit;
    api::Tracker t(model, o);
    t.init(api::view_of(clip()[0]), api::Box{b.x, b.y, b.w, b.h});
    std::vector<api::TrackOutput> out;
    for (int i = 1; i < kFrames; ++i) out.push_back(t.track(api::view_of(clip()[size_t(i)])));
    return out;
}

// Every output but the wall time, bit for bit.
void check_identical(const std::vector<api::TrackOutput>& got, const std::vector<api::TrackOutput>& want) {
    REQUIRE(got.size() == want.size());
    for (size_t i = 0; i < got.size(); ++i) {
        INFO("frame " << want[i].frame);
        CHECK(got[i].frame == want[i].frame);
        CHECK(got[i].box.x == want[i].box.x);
        CHECK(got[i].box.y == want[i].box.y);
        CHECK(got[i].box.w == want[i].box.w);
        CHECK(got[i].box.h == want[i].box.h);
        CHECK(got[i].conf == want[i].conf);
        CHECK(got[i].score == want[i].score);
        CHECK(got[i].score_perturbed == want[i].score_perturbed);
        CHECK(got[i].score_avg == want[i].score_avg);
        CHECK(got[i].exit == want[i].exit);
        CHECK(got[i].non_finite == want[i].non_finite);
        CHECK(got[i].center_offset_x == want[i].center_offset_x);
        CHECK(got[i].center_offset_y == want[i].center_offset_y);
    }
}

// Two Trackers with these options, tracking the clip at the same time in two threads.
std::pair<std::vector<api::TrackOutput>, std::vector<api::TrackOutput>> track_clip_twice_at_once(
    const std::shared_ptr<const api::Model>& model, const api::Options& o) {
    std::vector<api::TrackOutput> a, b;
    std::thread ta([&] { a = track_clip(model, o); });
    std::thread tb([&] { b = track_clip(model, o); });
    ta.join();
    tb.join();
    return {a, b};
}

}  // namespace

TEST_CASE("two Trackers with one thread each, sharing a Model, in two threads: what one gives alone") {
    api::set_num_threads(1);
    const auto model = api::Model::load(tiny());
    const std::vector<api::TrackOutput> alone = track_clip(model, with_threads(1));
    REQUIRE(alone.size() == size_t(kFrames - 1));
    for (int round = 0; round < 2; ++round) {
        INFO("round " << round);
        const auto [a, b] = track_clip_twice_at_once(model, with_threads(1));
        check_identical(a, alone);
        check_identical(b, alone);
    }
    // And the same as a Tracker on the (1-thread) process pool.
    check_identical(track_clip(model, with_threads(0)), alone);
}

TEST_CASE("a Tracker's own pool of 2 threads gives what 1 thread gives") {
    api::set_num_threads(1);
    const auto model = api::Model::load(tiny());
    const std::vector<api::TrackOutput> one = track_clip(model, with_threads(1));
    check_identical(track_clip(model, with_threads(2)), one);
    // Two such Trackers at once (more threads than this machine may have cores: slower, same bits).
    const auto [a, b] = track_clip_twice_at_once(model, with_threads(2));
    check_identical(a, one);
    check_identical(b, one);
}

TEST_CASE("set_num_threads while a Tracker runs on the process pool: frames finish on the pool they began on") {
    api::set_num_threads(1);
    const auto model = api::Model::load(tiny());
    const std::vector<api::TrackOutput> alone = track_clip(model, with_threads(0));
    std::atomic<bool> done{false};
    std::vector<api::TrackOutput> got;
    std::thread t([&] {
        got = track_clip(model, with_threads(0));
        done = true;
    });
    for (int n = 0; !done; ++n) {
        api::set_num_threads(1 + n % 2);
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    t.join();
    check_identical(got, alone);
    api::set_num_threads(1);
}

TEST_CASE("Options.threads: 0..256, anything else a clear std::invalid_argument") {
    const auto model = api::Model::load(tiny());
    CHECK(api::Options().threads == 0);
    for (int bad : {-1, -100, 257}) {
        INFO("threads " << bad);
        try {
            api::Tracker t(model, with_threads(bad));
            FAIL("accepted");
        } catch (const std::invalid_argument& e) {
            const std::string what = e.what();
            CHECK(what.find("Options.threads") != std::string::npos);
            CHECK(what.find("0..256") != std::string::npos);
            CHECK(what.find("got " + std::to_string(bad)) != std::string::npos);
        }
    }
    for (int ok : {0, 1, 2}) CHECK_NOTHROW(api::Tracker(model, with_threads(ok)));
}
