#include "bench/parallel_trackers.h"

#include <exot/exot.h>  // the public API: Trackers as an embedding program runs them
#include "tracker/api/image_view.h"
#include "tracker/api/precision_map.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <thread>

namespace exot {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kWarmFrames = 3;

struct Span {
    Clock::time_point begin, end;
};

// Frame i of the tracked sequence: the frames after the first, cycled.
const Image& tracked_frame(const std::vector<Image>& frames, int i) {
    return frames.size() > 1 ? frames[1 + size_t(i) % (frames.size() - 1)] : frames[0];
}

// One Tracker on its own 1-thread pool: init, warm-up, then `count` timed frames. `ready`
// (when given) is a start line: timing begins once all `expected` Trackers are warm.
Span run_one(const std::shared_ptr<const api::Model>& model, const std::vector<Image>& frames, const Box& init,
             int count, std::atomic<int>* ready, int expected) {
    api::Options o;
    o.threads = 1;
    api::Tracker t(model, o);
    t.init(api::view_of(frames[0]), api::Box{init.x, init.y, init.w, init.h});
    for (int i = 0; i < kWarmFrames; ++i) t.track(api::view_of(tracked_frame(frames, i)));
    if (ready) {
        ready->fetch_add(1);
        while (ready->load() < expected) std::this_thread::yield();
    }
    Span s;
    s.begin = Clock::now();
    for (int i = 0; i < count; ++i) t.track(api::view_of(tracked_frame(frames, kWarmFrames + i)));
    s.end = Clock::now();
    return s;
}

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

}  // namespace

ParallelTrackersFigures measure_parallel_trackers(const std::string& weights_path, Precision precision,
                                                  const std::vector<Image>& frames, const Box& init, int trackers,
                                                  int count) {
    if (trackers < 2 || count < 1 || frames.empty())
        throw std::invalid_argument("measure_parallel_trackers: needs >= 2 trackers, >= 1 frame to time and a frame");
    const auto model =
        api::Model::load(weights_path, api::api_precision(precision));
    ParallelTrackersFigures f;
    f.trackers = trackers;
    f.frames = count;
    const Span alone = run_one(model, frames, init, count, nullptr, 0);
    f.one_fps = count / seconds(alone.begin, alone.end);

    std::vector<Span> spans(static_cast<size_t>(trackers));
    std::vector<std::exception_ptr> errors(static_cast<size_t>(trackers));
    std::atomic<int> ready{0};
    std::vector<std::thread> threads;
    for (int k = 0; k < trackers; ++k)
        threads.emplace_back([&, k] {
            try {
                spans[size_t(k)] = run_one(model, frames, init, count, &ready, trackers);
            } catch (...) {
                errors[size_t(k)] = std::current_exception();
                ready.fetch_add(1);  // the others must not wait for this one
            }
        });
    for (std::thread& t : threads) t.join();
    for (const std::exception_ptr& e : errors)
        if (e) std::rethrow_exception(e);
    Clock::time_point begin = spans[0].begin, end = spans[0].end;
    for (const Span& s : spans) {
        begin = std::min(begin, s.begin);
        end = std::max(end, s.end);
    }
    f.parallel_fps = double(trackers) * count / seconds(begin, end);
    return f;
}

std::string describe(const ParallelTrackersFigures& f) {
    char line[256];
    std::snprintf(line, sizeof line,
                  "trackers side by side: 1 tracker x 1 thread %.1f frames/s; %d trackers x 1 thread (one model) "
                  "%.1f frames/s together = %.2fx (target >= 1.6x for 2 on two free cores)",
                  f.one_fps, f.trackers, f.parallel_fps, f.ratio());
    return line;
}

std::string to_json(const ParallelTrackersFigures& f) {
    if (f.trackers == 0) return "null";
    char obj[256];
    std::snprintf(obj, sizeof obj,
                  "{\"trackers\": %d, \"frames\": %d, \"one_tracker_fps\": %.3f, \"parallel_fps\": %.3f, "
                  "\"ratio\": %.4f}",
                  f.trackers, f.frames, f.one_fps, f.parallel_fps, f.ratio());
    return obj;
}

}  // namespace exot
