// The public API (exot/exot.h) over the internal tracker: converts the caller's frames,
// maps results, and keeps every internal type out of the public header.
#include <exot/exot.h>  // the public API, included as its users include it

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "engine/thread_pool.h"
#include "tracker/model/exot_network.h"
#include "tracker/core/clock.h"
#include "tracker/core/metric_offset.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/io/image_codec.h"
#include "tracker/api/precision_map.h"

#ifndef EXOT_VERSION
#define EXOT_VERSION "unknown"
#endif

namespace exot {
namespace api {

namespace {

constexpr int kMaxThreads = 256;  // per pool: set_num_threads and Options.threads

exot::PixelFormat internal_format(PixelFormat f) {
    switch (f) {
        case PixelFormat::RGB8: return exot::PixelFormat::RGB8;
        case PixelFormat::BGR8: return exot::PixelFormat::BGR8;
        case PixelFormat::RGBA8: return exot::PixelFormat::RGBA8;
        case PixelFormat::BGRA8: return exot::PixelFormat::BGRA8;
        case PixelFormat::GRAY8: return exot::PixelFormat::GRAY8;
    }
    throw std::invalid_argument("exot: unknown pixel format " + std::to_string(static_cast<int>(f)));
}

exot::Image to_image(const FrameView& v, const char* what) {
    const exot::PixelFormat fmt = internal_format(v.format);
    if (v.width <= 0 || v.height <= 0)
        throw std::invalid_argument(std::string(what) + ": frame size must be positive (got " +
                                    std::to_string(v.width) + "x" + std::to_string(v.height) + ")");
    const size_t stride = v.stride ? v.stride : static_cast<size_t>(v.width) * bytes_per_pixel(fmt);
    try {
        return image_from_pixels(v.data, v.width, v.height, stride, fmt);
    } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string(what) + ": " + e.what());
    }
}

exot::Box to_box(const Box& b) { return exot::Box{b.x, b.y, b.w, b.h}; }

}  // namespace

struct Model::Impl {
    std::shared_ptr<const ExotWeights> weights;
};

Model::Model(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Model::~Model() = default;

std::shared_ptr<const Model> Model::load(const std::string& path) { return load(path, Precision::FP32); }

std::shared_ptr<const Model> Model::load(const std::string& path, Precision precision) {
    auto impl = std::make_unique<Impl>();
    try {
        impl->weights = ExotWeights::load(path, internal_precision(precision));
    } catch (const std::runtime_error&) {
        throw;
    } catch (const std::exception& e) {
        throw std::runtime_error(path + ": " + e.what());
    }
    return std::shared_ptr<const Model>(new Model(std::move(impl)));
}

bool Model::exit_aware() const { return impl_->weights->cfg.ood_head; }
int Model::search_size() const { return impl_->weights->cfg.search_size; }
int Model::template_size() const { return impl_->weights->cfg.template_size; }
double Model::default_epsilon() const { return impl_->weights->cfg.odin_epsilon; }
int Model::default_exit_window() const { return impl_->weights->cfg.exit_window; }
double Model::default_exit_threshold() const { return impl_->weights->cfg.exit_threshold; }

Precision Model::precision() const {
    return api_precision(impl_->weights->precision);
}

std::string Model::describe() const {
    const ExotConfig& c = impl_->weights->cfg;
    return c.model + ": search " + std::to_string(c.search_size) + " px, template " + std::to_string(c.template_size) +
           " px, width " + std::to_string(c.hidden_dim) + ", " + std::to_string(c.enc_layers) + "+" +
           std::to_string(c.dec_layers) + " transformer layers, " + (c.ood_head ? "exit-aware" : "no OOD head") + ", " +
           precision_name(impl_->weights->precision);
}

const char* track_state_name(TrackState state) {
    switch (state) {
        case TrackState::Tracking: return "tracking";
        case TrackState::Held: return "held";
        case TrackState::Exited: return "exited";
    }
    return "?";
}

struct Tracker::Impl {
    MetricCamera camera;
    std::shared_ptr<const Model> model;    // keeps the packed weights alive; shared, never copied
    std::unique_ptr<ThreadPool> own_pool;  // Options.threads > 0; null: the process pool
    TrackingLoop tracker;                   // this Tracker's state, graph buffers and arena
    Impl(std::shared_ptr<const Model> m, std::shared_ptr<const ExotWeights> w, const TrackerOptions& o, int threads)
        : model(std::move(m)),
          own_pool(threads > 0 ? std::make_unique<ThreadPool>(threads) : nullptr),
          tracker(on_own_pool([&] { return TrackingLoop(std::move(w), o); })) {}

    // Runs fn with this Tracker's pool as the kernels' current pool. The process pool is held
    // for the call, so a set_num_threads meanwhile replaces it only for later calls.
    template <class Fn>
    auto on_own_pool(Fn&& fn) -> decltype(fn()) {
        if (own_pool) {
            const PoolScope scope(*own_pool);
            return fn();
        }
        const std::shared_ptr<ThreadPool> shared = process_pool();
        const PoolScope scope(*shared);
        return fn();
    }
};

Tracker::Tracker(std::shared_ptr<const Model> model, const Options& options) {
    if (!model) throw std::invalid_argument("exot::api::Tracker: null model");
    if (!std::isfinite(options.epsilon))
        throw std::invalid_argument("exot::api::Tracker: epsilon is not a finite number");
    if (options.threads < 0 || options.threads > kMaxThreads)
        throw std::invalid_argument("exot::api::Tracker: Options.threads must be in 0.." + std::to_string(kMaxThreads) +
                                    " (0 = the process setting of set_num_threads; got " +
                                    std::to_string(options.threads) + ")");
    if (options.exit_frames_on < 1 || options.exit_frames_off < 1)
        throw std::invalid_argument("exot::api::Tracker: exit_frames_on and exit_frames_off must be >= 1");
    MetricCamera camera;
    if (options.camera.fx != 0 || options.camera.fy != 0 || options.camera.depth_m != 0 || options.camera.px_per_mm != 0) {
        camera = MetricCamera{options.camera.fx, options.camera.fy,      options.camera.cx,
                              options.camera.cy, options.camera.depth_m, options.camera.px_per_mm};
        try {
            check_metric_camera(camera);
        } catch (const std::invalid_argument& e) {
            throw std::invalid_argument(std::string("exot::api::Tracker: camera: ") + e.what());
        }
    }
    TrackerOptions o;
    o.exit_hold = options.exit_hold < 0 ? -1 : options.exit_hold > 0 ? 1 : 0;
    o.exit_frames_on = options.exit_frames_on;
    o.exit_frames_off = options.exit_frames_off;
    o.epsilon = options.epsilon;
    o.exit_window = options.exit_window;
    o.exit_threshold = options.exit_threshold;
    o.odin = options.odin;
    std::shared_ptr<const ExotWeights> weights = model->impl_->weights;
    impl_ = std::make_unique<Impl>(std::move(model), std::move(weights), o, options.threads);
    impl_->camera = camera;
}

Tracker::~Tracker() = default;
Tracker::Tracker(Tracker&&) noexcept = default;
Tracker& Tracker::operator=(Tracker&&) noexcept = default;

void Tracker::init(const FrameView& frame, const Box& box) {
    if (!impl_) throw std::runtime_error("exot::api::Tracker::init: the tracker was moved from");
    const exot::Image im = to_image(frame, "exot::api::Tracker::init");
    try {
        impl_->on_own_pool([&] { impl_->tracker.initialize(im, to_box(box)); });
    } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("exot::api::Tracker::init: ") + e.what());
    }
}

TrackOutput Tracker::track(const FrameView& frame) { return track(frame, std::numeric_limits<double>::quiet_NaN()); }

TrackOutput Tracker::track(const FrameView& frame, double capture_time) {
    if (!impl_) throw std::runtime_error("exot::api::Tracker::track: the tracker was moved from");
    if (!impl_->tracker.initialized()) throw std::runtime_error("exot::api::Tracker::track: call init() first");
    const auto t0 = std::chrono::steady_clock::now();
    const exot::Image im = to_image(frame, "exot::api::Tracker::track");
    FrameResult r;
    try {
        r = impl_->on_own_pool([&] { return impl_->tracker.track(im); });
    } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("exot::api::Tracker::track: ") + e.what());
    }
    TrackOutput out;
    out.frame = r.frame;
    out.state = r.state == exot::TrackState::Tracking ? TrackState::Tracking
                : r.state == exot::TrackState::Held   ? TrackState::Held
                                                      : TrackState::Exited;
    out.frames_since_measured = r.frames_since_measured;
    out.exit_event = r.exit_event;
    out.return_event = r.return_event;
    out.width = r.width;
    out.height = r.height;
    out.t_capture = capture_time;
    out.ms_network = r.ms;
    out.box = Box{r.box.x, r.box.y, r.box.w, r.box.h};
    out.conf = r.conf;
    out.score = r.score;
    out.score_perturbed = r.score_perturbed;
    out.score_avg = r.score_avg;
    out.exit = r.exit;
    out.non_finite = r.non_finite;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    if (r.measured()) {
        center_offset(r.box, im.width, im.height, &out.center_offset_x, &out.center_offset_y);
    } else {
        out.center_offset_x = out.center_offset_y = nan;
    }
    out.has_offset_m = impl_->camera.enabled();
    if (out.has_offset_m && r.measured()) metric_offset(r.box, impl_->camera, &out.offset_m_x, &out.offset_m_y);
    out.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    out.t_done = monotonic_seconds();
    out.t_done_wall = wall_seconds();
    return out;
}

bool Tracker::initialized() const { return impl_ && impl_->tracker.initialized(); }
double Tracker::epsilon() const { return impl_ ? impl_->tracker.epsilon() : 0; }
int Tracker::exit_window() const { return impl_ ? impl_->tracker.exit_decision().window() : 0; }
double Tracker::exit_threshold() const { return impl_ ? impl_->tracker.exit_decision().threshold() : 0; }

void set_num_threads(int threads) {
    if (threads < 1 || threads > kMaxThreads)
        throw std::invalid_argument("exot::api::set_num_threads: threads must be in 1.." + std::to_string(kMaxThreads) +
                                    " (got " + std::to_string(threads) + ")");
    exot::set_num_threads(threads);  // frames running meanwhile keep the pool they started on
}

int num_threads() { return exot::num_threads(); }

Image load_image(const std::string& path) {
    exot::Image im = exot::load_image(path);
    Image out;
    out.width = im.width;
    out.height = im.height;
    out.rgb = std::move(im.rgb);
    return out;
}

std::string version() { return EXOT_VERSION; }

}  // namespace api
}  // namespace exot
