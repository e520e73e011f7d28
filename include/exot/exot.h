// The EXOT tracker's public C++ API, for programs that embed it (a robot's control loop).
// Installed as <prefix>/include/exot/exot.h; link the CMake target ExotEngine::exot
// (find_package(ExotEngine)). Depends on the C++ standard library only.
//
//   auto model = exot::api::Model::load("exot.exot");        // once; shared read-only
//   exot::api::Tracker tracker(model);
//   tracker.init(frame, {x, y, w, h});                        // the target in the first frame
//   for (each new frame) {
//       exot::api::TrackOutput out = tracker.track(frame, capture_time_s);
//       if (out.state == exot::api::TrackState::Tracking) steer(out.center_offset_x, out.center_offset_y);
//       else if (out.state == exot::api::TrackState::Exited) stop_following();   // wait for return_event
//       // Held: the box is where the target was last seen; neither steer on it nor stop yet
//   }
//
// Errors are exceptions with a one-line message: std::invalid_argument for bad arguments
// (null pixels, a frame size that is not positive or exceeds 2^26 pixels = 8192 x 8192, a
// stride shorter than a row or impossibly long, a bad box, unknown format), std::runtime_error for everything else (a
// missing or corrupt weights file, track() before init()).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace exot {
namespace api {

// Top-left corner and size in pixels of the full frame.
struct Box {
    double x = 0, y = 0, w = 0, h = 0;
};

// Byte order of a pixel in the caller's buffer.
enum class PixelFormat { RGB8, BGR8, RGBA8, BGRA8, GRAY8 };

// A frame in the caller's memory; not copied beyond the call it is passed to.
struct FrameView {
    const uint8_t* data = nullptr;
    int width = 0, height = 0;
    size_t stride = 0;  // bytes from one row to the next; 0 = width * bytes per pixel
    PixelFormat format = PixelFormat::RGB8;
};

// What a frame's box is (TrackOutput.state):
enum class TrackState {
    Tracking,  // the box is this frame's measurement of the target
    Held,      // the frame scored below the exit threshold (or the network gave NaN/Inf) while the
               // exit flag is down: the box is where the target was last seen, not a measurement
    Exited     // the exit flag is up: the target has left the view; the box is the last-seen place
};
const char* track_state_name(TrackState state);  // "tracking", "held", "exited"

struct TrackOutput {
    int frame = 0;  // 1 for the first frame after init(), then 2, 3, ...
    TrackState state = TrackState::Tracking;
    int frames_since_measured = 0;  // 0 when state == Tracking, else frames since the last Tracking frame
    bool exit_event = false;        // the exit flag went up on this frame
    bool return_event = false;      // the exit flag went down on this frame: the target is back
    Box box;        // the target in frame pixels (the last-seen place unless state == Tracking)
    float conf = 0;             // template-update confidence in [0, 1]
    float score = 0;            // out-of-distribution score of the frame (higher = target present)
    float score_perturbed = 0;  // the same after the ODIN input perturbation
    float score_avg = 0;        // moving average of score_perturbed: what the exit decision uses
    bool exit = false;          // the tracker says the target has left the view
    bool non_finite = false;    // the network produced NaN/Inf: no measurement, box = previous box
    int width = 0, height = 0;  // the frame's size
    // Times: t_capture as passed to track() (NaN when not given); t_done when the result was
    // ready, in steady_clock seconds (CLOCK_MONOTONIC on Linux, the clock V4L2 stamps buffers
    // with) and as Unix time (system_clock seconds since 1970).
    double t_capture = std::numeric_limits<double>::quiet_NaN();
    double t_done = 0, t_done_wall = 0;
    double ms = 0;              // wall time of this call (the copy of the frame included)
    double ms_network = 0;      // of which: the tracker's step (crop, network, scores)
    // Box centre minus image centre, in pixels (+x right, +y down); NaN unless state == Tracking.
    double center_offset_x = 0, center_offset_y = 0;
    // With Options.camera set: the box centre's offset from the optical axis in metres, camera
    // frame (x right, y down), X = (u - cx) Z / fx, Y = (v - cy) Z / fy with Z = depth_m, or
    // X = (u - cx) / (1000 px_per_mm), Y = (v - cy) / (1000 px_per_mm); (u, v) the box centre.
    // NaN unless state == Tracking; has_offset_m says whether a camera was given.
    bool has_offset_m = false;
    double offset_m_x = std::numeric_limits<double>::quiet_NaN(), offset_m_y = std::numeric_limits<double>::quiet_NaN();
};

// A pinhole camera looking at a plane at a known distance, for TrackOutput.offset_m_*.
struct CameraModel {
    double fx = 0, fy = 0, cx = 0, cy = 0;  // intrinsics in pixels; fx = 0: no camera model
    double depth_m = 0;    // the plane's distance along the optical axis, metres; or
    double px_per_mm = 0;  // the plane's scale in pixels per millimetre (exactly one of the two > 0)
};

struct Options {
    double epsilon = -1;  // ODIN step; < 0: the weights file's value
    int exit_window = -1;  // frames in the moving average; < 1: the file's value
    double exit_threshold = std::numeric_limits<double>::quiet_NaN();  // NaN: the file's value
    bool odin = true;  // false: skip the perturbation (faster; score_perturbed = score)
    int exit_hold = -1;  // hold the search state where the target was last seen: 0 off, 1 on, < 0 the file's
    // Hysteresis of the exit flag: it goes up after exit_frames_on consecutive frames whose
    // moving average is below the threshold and down after exit_frames_off at or above it
    // (1 and 1: frame by frame). Below 1: std::invalid_argument.
    int exit_frames_on = 1, exit_frames_off = 1;
    CameraModel camera;  // fx > 0: fill TrackOutput.offset_m_* (a bad model: std::invalid_argument)
    // Threads of this Tracker's network: n in 1..256 gives the Tracker a pool of its own (the
    // calling thread plus n - 1 workers; 1 = everything on the calling thread); 0 = the process
    // pool of set_num_threads. Negative or above 256: std::invalid_argument.
    int threads = 0;
};

// The arithmetic of the network. FP32 (the default) reproduces the reference's rounding; BF16
// holds the weights in bfloat16 and rounds the activations entering each convolution and
// linear layer to it, with fp32 sums (about twice as fast; needs a CPU with AVX512_BF16).
// FP32_FAST and BF16_FAST run the 3x3 stride-1 convolutions as Winograd (fewer products,
// results within about 1e-5 (fp32) of the direct convolution's scale; not the parity mode).
// INT8 quantises the convolution and linear weights per output channel and the activations
// entering them per row at run time (no calibration step), with exact int32 sums; it runs on
// AVX512_VNNI, AVX-VNNI, AVX2 and portable kernels (at the AVX-512 level it needs AVX512_VNNI).
enum class Precision { FP32, BF16, FP32_FAST, BF16_FAST, INT8 };

// Loaded, packed weights. Immutable once loaded: any number of Trackers, in any threads,
// share one Model.
class Model {
public:
    // Reads and verifies a .exot file. Throws std::runtime_error naming the file, or saying why
    // this CPU cannot run the precision.
    static std::shared_ptr<const Model> load(const std::string& path);
    static std::shared_ptr<const Model> load(const std::string& path, Precision precision);
    ~Model();
    Model(const Model&) = delete;
    Model& operator=(const Model&) = delete;

    bool exit_aware() const;     // has the OOD head (otherwise exit is always false)
    int search_size() const;     // network input sizes, pixels
    int template_size() const;
    double default_epsilon() const;
    int default_exit_window() const;
    double default_exit_threshold() const;
    Precision precision() const;
    std::string describe() const;  // one line: sizes, widths, defaults

private:
    struct Impl;
    friend class Tracker;
    explicit Model(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

// Follows one target. Each Tracker keeps its own state and buffers (about the network's
// activations); the packed weights stay in the shared Model.
//
// Threading. Calls on one Tracker must not overlap; calls on different Trackers may come from
// any threads at the same time, with no lock between them:
//   - Trackers with their own pools (Options.threads > 0) run side by side, each on its own
//     threads; for them to run at full speed the pools together should not ask for more threads
//     than the machine has cores (more still computes correctly, the threads then share cores).
//   - Trackers on the process pool (Options.threads = 0) share its workers: at any moment one
//     network operation of one of them has the workers, and concurrent operations of the others
//     run on their own calling threads meanwhile.
// The outputs do not depend on any of this: the network's work is split over output elements,
// never inside a sum, so a Tracker gives the same bits with 1 or n threads, on its own pool or
// the process pool, alone or next to other Trackers (same Model, same frames).
class Tracker {
public:
    explicit Tracker(std::shared_ptr<const Model> model, const Options& options = Options());
    ~Tracker();
    Tracker(Tracker&&) noexcept;
    Tracker& operator=(Tracker&&) noexcept;
    Tracker(const Tracker&) = delete;
    Tracker& operator=(const Tracker&) = delete;

    // Starts (or restarts) on `frame` with the target at `box`. Throws std::invalid_argument
    // for a bad frame or a box that is empty, not finite, or outside the frame.
    void init(const FrameView& frame, const Box& box);
    // The target in the next frame, which must have the init() frame's size (another size:
    // std::invalid_argument; init() again to change it). `capture_time` (any clock, seconds) is
    // returned in TrackOutput.t_capture. Throws std::runtime_error before init(), and
    // std::invalid_argument for a bad frame (as init()).
    TrackOutput track(const FrameView& frame);
    TrackOutput track(const FrameView& frame, double capture_time);

    bool initialized() const;
    double epsilon() const;         // the values in effect (options or the model's defaults)
    int exit_window() const;
    double exit_threshold() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Threads of the process pool, which every Tracker with Options.threads = 0 shares; 1..256,
// default 1. May be called while such Trackers are running: a frame in progress finishes on the
// pool it started on, later calls use the new one.
void set_num_threads(int threads);
int num_threads();

// An owned RGB image, for reading frames from files in tests and tools.
struct Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;  // width * height * 3, rows without padding
    FrameView view() const {
        FrameView v;
        v.data = rgb.data();
        v.width = width;
        v.height = height;
        v.stride = static_cast<size_t>(width) * 3;
        v.format = PixelFormat::RGB8;
        return v;
    }
};

// Decodes a PNG, JPEG or BMP file. Throws std::runtime_error naming the file.
Image load_image(const std::string& path);

// "0.1.0"
std::string version();

}  // namespace api
}  // namespace exot
