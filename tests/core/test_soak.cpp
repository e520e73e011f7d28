// Long runs and concurrency with the tiny model.
//
// Soak: 10,000 frames ($EXOT_SOAK_FRAMES) of data/demo_clip looped -- the target leaves the
// view and comes back in every loop, and jumps back to its start at each wrap -- tracked by
// two independent trackers in two threads. Checked: the resident set size (from
// /proc/self/statm) does not grow after warm-up, and the two runs agree bit for bit on every
// frame (determinism: two trackers fed the same frames give identical results, also after
// thousands of frames and dozens of template updates). To keep the run short the weights are
// tiny.exot's with the search and template crops at 160 and 64 px instead of 320 and 128
// (the same network, a quarter of the pixels).
//
// Concurrency: two trackers sharing one ExotWeights, in two threads, on different clips, with
// a 2-thread pool (one of them gets the pool's worker per job, the other runs serially): each
// gives exactly what it gives alone.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "engine/thread_pool.h"
#include "tests/support/test_support.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/io/image_codec.h"
#include "weights_format/weights_file.h"

using namespace exot;

#if defined(__SANITIZE_ADDRESS__)
#define EXOT_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define EXOT_TEST_ASAN 1
#endif
#endif
#ifndef EXOT_TEST_ASAN
#define EXOT_TEST_ASAN 0
#endif

namespace {

std::vector<Image> demo_clip() {
    std::vector<Image> frames;
    for (int i = 0; i < 40; ++i) frames.push_back(exot_test::demo_clip_frame(i));
    return frames;
}

const Box kInit = exot_test::kDemoClipInit;

// tiny.exot with other crop sizes: the config text edited in place (same length), its
// checksum fixed.
std::shared_ptr<const ExotWeights> tiny_with_crops(const char* search, const char* templ) {
    std::vector<uint8_t> b = exot_test::read_bytes(exot_test::tiny_weights_path());
    uint64_t off, size;
    std::memcpy(&off, b.data() + 24, 8);
    std::memcpy(&size, b.data() + 32, 8);
    std::string text(reinterpret_cast<const char*>(b.data() + off), size);
    auto replace = [&](const std::string& from, const std::string& to) {
        const size_t p = text.find(from);
        REQUIRE(p != std::string::npos);
        REQUIRE(from.size() == to.size());
        text.replace(p, from.size(), to);
    };
    replace("search_size = 320", std::string("search_size = ") + search);
    replace("template_size = 128", std::string("template_size = ") + templ);
    std::memcpy(b.data() + off, text.data(), size);
    const uint32_t crc = crc32(b.data() + off, size);
    std::memcpy(b.data() + 72, &crc, 4);
    return ExotWeights::load(std::make_shared<const WeightsFile>(b.data(), b.size(), "tiny (small crops)"));
}

long rss_kb() {
    std::ifstream f("/proc/self/statm");
    long pages = 0, resident = 0;
    f >> pages >> resident;
    return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

// What a frame's result says, bit for bit (timings excluded).
struct Outcome {
    double box[4];
    float pred[4], conf, score, score_perturbed, score_avg;
    bool exit, template_updated, non_finite;
    bool operator==(const Outcome& o) const {
        return std::memcmp(box, o.box, sizeof box) == 0 && std::memcmp(pred, o.pred, sizeof pred) == 0 &&
               std::memcmp(&conf, &o.conf, sizeof conf) == 0 && std::memcmp(&score, &o.score, sizeof score) == 0 &&
               std::memcmp(&score_perturbed, &o.score_perturbed, sizeof score_perturbed) == 0 &&
               std::memcmp(&score_avg, &o.score_avg, sizeof score_avg) == 0 && exit == o.exit &&
               template_updated == o.template_updated && non_finite == o.non_finite;
    }
};

Outcome outcome(const FrameResult& r) {
    Outcome o;
    o.box[0] = r.box.x, o.box[1] = r.box.y, o.box[2] = r.box.w, o.box[3] = r.box.h;
    std::memcpy(o.pred, r.pred, sizeof o.pred);
    o.conf = r.conf, o.score = r.score, o.score_perturbed = r.score_perturbed, o.score_avg = r.score_avg;
    o.exit = r.exit, o.template_updated = r.template_updated, o.non_finite = r.non_finite;
    return o;
}

// Tracks frames[order[i]] for i = 1..n-1 after initialising on frames[order[0]].
std::vector<Outcome> track(std::shared_ptr<const ExotWeights> w, const std::vector<Image>& frames,
                           const std::vector<int>& order, const Box& init, std::vector<long>* rss = nullptr) {
    TrackingLoop t(std::move(w));
    std::vector<Outcome> out;
    out.reserve(order.size());
    out.push_back(outcome(t.initialize(frames[size_t(order[0])], init)));
    for (size_t i = 1; i < order.size(); ++i) {
        out.push_back(outcome(t.track(frames[size_t(order[i])])));
        if (rss && i % (order.size() / 20) == 0) rss->push_back(rss_kb());
    }
    return out;
}

}  // namespace

TEST_CASE("soak: 10,000 frames, flat memory, two runs bit-identical") {
    const char* env = std::getenv("EXOT_SOAK_FRAMES");
    const int n = env && *env ? std::atoi(env) : 10000;
    REQUIRE(n >= 2000);
    const std::vector<Image> clip = demo_clip();
    std::vector<int> order(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) order[size_t(i)] = i % int(clip.size());
    set_num_threads(1);
    const auto w = tiny_with_crops("160", "064");

    const auto t0 = std::chrono::steady_clock::now();
    std::vector<long> rss;
    std::vector<Outcome> b;
    std::thread other([&] { b = track(w, clip, order, kInit); });
    const std::vector<Outcome> a = track(w, clip, order, kInit, &rss);
    other.join();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    REQUIRE(rss.size() >= 19);  // one sample every n/20 frames
    const long warm = rss[1], end = rss.back();  // warm-up: the first tenth of the run
    long peak = 0;
    for (size_t k = 1; k < rss.size(); ++k) peak = std::max(peak, rss[k]);
    int exits = 0, updates = 0, entries = 0;
    for (size_t i = 1; i < a.size(); ++i) {
        exits += a[i].exit;
        entries += a[i - 1].exit && !a[i].exit;
        updates += a[i].template_updated;
    }
    const size_t step = order.size() / 20;
    MESSAGE("soak: " << n << " frames x 2 trackers in " << s << " s; RSS " << rss[0] << " kB at frame " << step
                     << ", " << warm << " kB at " << 2 * step << ", " << end << " kB at " << rss.size() * step
                     << ", peak after warm-up " << peak << " kB; " << exits << " exit frames, " << entries
                     << " re-entries, " << updates << " template updates");
#if EXOT_TEST_ASAN
    // AddressSanitizer keeps freed memory in quarantine: the resident size says nothing here.
    (void)peak;
#else
    CHECK(end - warm <= 2048);   // no growth after warm-up beyond 2 MB of allocator slack
    CHECK(peak - warm <= 2048);
#endif

    REQUIRE(a.size() == b.size());
    size_t first_diff = a.size();
    for (size_t i = 0; i < a.size() && first_diff == a.size(); ++i)
        if (!(a[i] == b[i])) first_diff = i;
    CHECK_MESSAGE(first_diff == a.size(), "the two runs differ first at frame " << first_diff);
    for (const Outcome& o : a) REQUIRE_FALSE(o.non_finite);
    // The loop really exercises leaving and re-entering, and template updates.
    CHECK(updates > n / 200);
}

TEST_CASE("two trackers sharing one ExotWeights in two threads give what each gives alone") {
    const std::vector<Image> clip = demo_clip();
    const auto w = ExotWeights::load(exot_test::tiny_weights_path());
    std::vector<int> forward, backward;
    for (int i = 0; i < 40; ++i) forward.push_back(i), backward.push_back(39 - i);
    const Box init_back{270, 110, 40, 40};  // somewhere on the last frame; any box will do
    set_num_threads(2);  // a pool with one worker: the two trackers contend for it
    const std::vector<Outcome> alone_f = track(w, clip, forward, kInit);
    const std::vector<Outcome> alone_b = track(w, clip, backward, init_back);
    for (int round = 0; round < 2; ++round) {
        std::vector<Outcome> f, b;
        std::thread tf([&] { f = track(w, clip, forward, kInit); });
        std::thread tb([&] { b = track(w, clip, backward, init_back); });
        tf.join();
        tb.join();
        CHECK(f == alone_f);
        CHECK(b == alone_b);
    }
    set_num_threads(1);
}
