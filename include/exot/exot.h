// The EXOT tracker's public C++ API, for programs that embed it (a robot's control loop).
// Installed as <prefix>/include/exot/exot.h; link the CMake target ExotEngine::exot
// (find_package(ExotEngine)). Depends on the C++ standard library only.
//
//   auto model = exot::api::Model::load("exot.exot");        // once; shared read-only
//   exot::api::Tracker tracker(model);
//   tracker.init(frame, {x, y, w, h});                        // the target in the first frame
//   for (each new frame) {
//       exot::api::TrackOutput out = tracker.track(frame);
//       if (out.exit) stop_following(); else steer(out.center_offset_x, out.center_offset_y);
//   }
//
// Errors are exceptions with a one-line message: std::invalid_argument for bad arguments
// (null pixels, a bad box, unknown format), std::runtime_error for everything else (a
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

struct TrackOutput {
    int frame = 0;  // 1 for the first frame after init(), then 2, 3, ...
    Box box;        // the target in frame pixels
    float conf = 0;             // template-update confidence in [0, 1]
    float score = 0;            // out-of-distribution score of the frame (higher = target present)
    float score_perturbed = 0;  // the same after the ODIN input perturbation
    float score_avg = 0;        // moving average of score_perturbed: what the exit decision uses
    bool exit = false;          // the tracker says the target has left the view
    bool non_finite = false;    // the network produced NaN/Inf: no measurement, box = previous box
    double ms = 0;              // wall time of this call
    // Box centre minus image centre, in pixels (+x right, +y down).
    double center_offset_x = 0, center_offset_y = 0;
};

struct Options {
    double epsilon = -1;  // ODIN step; < 0: the weights file's value
    int exit_window = -1;  // frames in the moving average; < 1: the file's value
    double exit_threshold = std::numeric_limits<double>::quiet_NaN();  // NaN: the file's value
    bool odin = true;  // false: skip the perturbation (faster; score_perturbed = score)
    // Threads of this Tracker's network: n in 1..256 gives the Tracker a pool of its own (the
    // calling thread plus n - 1 workers; 1 = everything on the calling thread); 0 = the process
    // pool of set_num_threads. Negative or above 256: std::invalid_argument.
    int threads = 0;
};

// The arithmetic of the network. FP32 (the default) reproduces the reference's rounding; BF16
// holds the weights in bfloat16 and rounds the activations entering each convolution and
// linear layer to it, with fp32 sums (about twice as fast; needs a CPU with AVX512_BF16).
// INT8 quantises the convolution and linear weights per output channel and the activations
// entering them per row at run time (no calibration step), with exact int32 sums; it runs on
// AVX512_VNNI, AVX-VNNI, AVX2 and portable kernels (at the AVX-512 level it needs AVX512_VNNI).
enum class Precision { FP32, BF16, INT8 };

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
    // The target in the next frame. Throws std::runtime_error before init().
    TrackOutput track(const FrameView& frame);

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
