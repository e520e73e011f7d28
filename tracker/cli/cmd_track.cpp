// `exot track`: follow the target through a folder of frames, a video file or a camera, and
// write results.tsv, JSON lines on stdout, and/or annotated frames with the exit plot.
#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "engine/thread_pool.h"
#include "tracker/cli/commands.h"
#include "tracker/cli/args.h"
#include "tracker/cli/tracker_options.h"
#include "tracker/eval/dataset.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/core/metric_offset.h"
#include "tracker/io/control_channel.h"
#include "tracker/io/frame_source.h"
#include "tracker/io/json_writer.h"
#include "tracker/io/output_paths.h"
#include "tracker/io/results_json.h"
#include "tracker/io/results_table.h"
#include "tracker/io/source_tracking.h"
#include "tracker/viz/visualize.h"

namespace exot {
namespace {

const char* kTrackUsage =
    "usage: exot track --weights W.exot (--frames DIR|VIDEO | --camera N|PATH) [--init x,y,w,h]\n"
    "                  [--out results.tsv] [--jsonl] [--visualize OUT_DIR|OUT.mp4|OUT.avi] [--max-frames N]\n"
    "                  [--threads N] [--epsilon E] [--exit-window W] [--exit-threshold PHI] [--exit-hold 0|1]\n"
    "                  [--no-odin]\n"
    "                  [--config OPTIONS.txt] [--dump DIR] [--replay REF.tsv] [--precision P] [--quiet]\n"
    "                  [--skip-bad-frames] [--control stdin|FIFO] [--camera-size WxH] [--camera-fps F]\n"
    "                  [--latest-frame 0|1] [--intrinsics fx,fy,cx,cy (--depth Z | --px-per-mm S)]\n"
    "                  [--exit-frames-on N] [--exit-frames-off N]\n"
    "--frames takes a folder of PNG/JPEG frames (name order; --init defaults to DIR/init.txt), a\n"
    "sequence folder in the TREK-150 layout (DIR/img/, DIR/groundtruth_rect.txt: --init defaults to\n"
    "its first box) or a video file (dynamic build only); --camera N reads /dev/videoN until\n"
    "--max-frames or Ctrl-C.\n"
    "At least one output: --out writes results.tsv; --jsonl prints one JSON object per frame on\n"
    "stdout (everything else goes to stderr); --visualize writes annotated frames into a folder\n"
    "(or a .mp4/.avi video) and the exit plot (OUT/exit_plot.png).\n"
    "--config reads odin_epsilon, exit_threshold, exit_window ('key = value' lines, as written by\n"
    "'exot calibrate --out'); --epsilon, --exit-window and --exit-threshold override it.\n"
    "--exit-hold 1 keeps the search region where the target was last seen on frames scored below\n"
    "the exit threshold (the file's exit_hold key is the default; upstream EXOT has no hold).\n"
    "--precision bf16 runs the convolutions and linear layers on bf16 weights and activations with\n"
    "fp32 sums (AVX512_BF16 only; an error elsewhere); fp32, the default, is the parity mode.\n"
    "fp32-fast and bf16-fast run the 3x3 stride-1 convolutions as Winograd F(4,3) / F(2,3) (fewer\n"
    "products, results a little further from the reference than fp32's; see the README).\n"
    "--precision int8 quantises the convolution and linear weights per output channel and their inputs\n"
    "per row at run time, with int32 sums (AVX512_VNNI, AVX-VNNI, AVX2 or portable kernels; README,\n"
    "Precision).\n"
    "--weights W.exot: the model. --threads N: threads of the network (default: the hardware threads).\n"
    "--epsilon E: the ODIN step; --exit-window W: frames in the moving average of the perturbed score;\n"
    "--exit-threshold PHI: exit when that average is below PHI (defaults: the weights file's).\n"
    "--no-odin: no ODIN perturbation (the exit decision uses the plain score). --quiet: no per-frame table.\n"
    "--dump DIR: frame 1's intermediate tensors in the fixtures' tensors.tsv layout.\n"
    "--replay REF.tsv: crop every frame around a reference run's state (its frames.tsv) and report\n"
    "how many frames agree.";

// The robot-loop options (README, "Tracking"), printed after the usage above.
const char* kTrackRobotUsage =
    "robot loop:\n"
    "  --camera N|PATH       /dev/videoN or a device path (e.g. /dev/v4l/by-id/usb-...-video-index0)\n"
    "  --camera-size WxH     size asked of the camera (default 640x480; the driver may pick the nearest)\n"
    "  --camera-fps F        frame rate asked of the camera\n"
    "  --latest-frame 0|1    1 (default for cameras): track the newest frame, dropping stale queued ones\n"
    "                        (the drop count is in the summary and the end record); 0: every frame in order\n"
    "  --skip-bad-frames     a folder frame that cannot be read is reported and skipped (cameras and videos\n"
    "                        always skip; a folder run stops on it without this flag)\n"
    "  --intrinsics fx,fy,cx,cy with --depth Z (metres) or --px-per-mm S: the box centre's offset from\n"
    "                        the optical axis in metres (offset_m in --jsonl; camera frame, x right, y down)\n"
    "  --control stdin|FIFO  line commands while running: 'init x,y,w,h', 'reset', 'quit'\n"
    "  --exit-frames-on N, --exit-frames-off N  hysteresis: frames below / at or above the threshold\n"
    "                        before the exit flag goes up / down (default 1, 1)\n"
    "SIGINT and SIGTERM end any run cleanly: summary, exit plot, end record (exit code 0 for a camera,\n"
    "128 + signal otherwise). With --jsonl a closed stdout (EPIPE) stops the run with a message.";

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int sig) { g_stop = sig; }

// --jsonl output: a line per record, flushed; a reader that went away (EPIPE with SIGPIPE
// ignored) or any other write failure stops the run.
class StdoutClosed : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

void put_json_line(const std::string& line) {
    errno = 0;
    if (std::fputs(line.c_str(), stdout) < 0 || std::fputc('\n', stdout) == EOF || std::fflush(stdout) != 0) {
        const int e = errno;
        std::clearerr(stdout);
        throw StdoutClosed(std::string("stdout: write failed (") + (e ? std::strerror(e) : "error") +
                           "): the reader of --jsonl has gone; stopping");
    }
}

MetricCamera metric_camera(const CliArgs& a) {
    MetricCamera c;
    if (!a.has("intrinsics")) {
        if (a.has("depth") || a.has("px-per-mm")) throw UsageError("--depth and --px-per-mm need --intrinsics fx,fy,cx,cy");
        return c;
    }
    const std::vector<double> k = parse_number_list(a.str("intrinsics"), "--intrinsics");
    if (k.size() != 4) throw UsageError("--intrinsics needs 4 numbers fx,fy,cx,cy (pixels)");
    c.fx = k[0], c.fy = k[1], c.cx = k[2], c.cy = k[3];
    if (a.has("depth") == a.has("px-per-mm")) throw UsageError("--intrinsics needs exactly one of --depth Z (metres) and --px-per-mm S");
    if (a.has("depth")) c.depth_m = a.number("depth", 0);
    if (a.has("px-per-mm")) c.px_per_mm = a.number("px-per-mm", 0);
    try {
        check_metric_camera(c);
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
    return c;
}

CameraOptions camera_options(const CliArgs& a) {
    CameraOptions c;
    c.device = a.str("camera");
    try {
        camera_device_path(c.device);
    } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--camera: ") + e.what());
    }
    if (a.has("camera-size")) {
        const std::string v = a.str("camera-size");
        int w = 0, h = 0;
        char tail = 0;
        if (std::sscanf(v.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 16 || h < 16 || w > 16384 || h > 16384)
            throw UsageError("--camera-size must be WxH (16..16384), got '" + v + "'");
        c.width = w, c.height = h;
    }
    if (a.has("camera-fps")) {
        c.fps = a.number("camera-fps", 0);
        if (!(c.fps > 0) || c.fps > 1000) throw UsageError("--camera-fps must be in (0, 1000]");
    }
    c.latest = a.integer("latest-frame", 1, 0, 1) == 1;
    return c;
}

std::string box_json(const Box& b) {
    return "{\"x\":" + json_shortest(b.x) + ",\"y\":" + json_shortest(b.y) + ",\"w\":" + json_shortest(b.w) +
           ",\"h\":" + json_shortest(b.h) + "}";
}

int run_track(const CliArgs& a, bool jsonl, bool* stdout_ok);

}  // namespace

int cmd_track(int argc, char** argv) {
    CliArgs a(argc, argv,
              {"weights", "frames", "camera", "init", "out", "visualize", "max-frames", "threads", "epsilon",
               "exit-window", "exit-threshold", "exit-hold", "dump", "replay", "config", "precision", "camera-size",
               "camera-fps", "latest-frame", "intrinsics", "depth", "px-per-mm", "control", "exit-frames-on",
               "exit-frames-off"},
              {"no-odin", "quiet", "jsonl", "help", "skip-bad-frames"});
    if (a.flag("help")) {
        std::puts(kTrackUsage);
        std::puts(kTrackRobotUsage);
        return 0;
    }
    const bool jsonl = a.flag("jsonl");
    bool stdout_ok = true;
    try {
        return run_track(a, jsonl, &stdout_ok);
    } catch (const StdoutClosed& e) {
        std::fprintf(stderr, "exot track: %s\n", e.what());
        return 1;
    } catch (const UsageError&) {
        throw;  // nothing ran: the usage message on stderr is the answer
    } catch (const std::exception& e) {
        // A program reading --jsonl learns why the stream ends.
        if (jsonl && stdout_ok) try {
                put_json_line(format_event("error", e.what()));
            } catch (const std::exception&) {
            }
        throw;
    }
}

namespace {

int run_track(const CliArgs& a, bool jsonl, bool* stdout_ok) {
    const std::string weights = a.required("weights");
    const Precision precision = precision_option(a);   // before opening the source
    if (a.has("frames") == a.has("camera")) throw UsageError("give exactly one of --frames DIR|VIDEO and --camera N|PATH");
    if (!a.has("out") && !jsonl && !a.has("visualize"))
        throw UsageError("nothing to write: give --out results.tsv, --jsonl and/or --visualize OUT");
    const bool camera = a.has("camera");
    if (!camera && (a.has("camera-size") || a.has("camera-fps") || a.has("latest-frame")))
        throw UsageError("--camera-size, --camera-fps and --latest-frame are options of --camera");
    const int max_frames = a.integer("max-frames", -1, 1, 1 << 30);
    const TrackerOptions opt = tracker_options(a);
    const MetricCamera metric = metric_camera(a);
    set_num_threads(a.integer("threads", default_threads(), 1, 256));
    const bool quiet = a.flag("quiet");
    // With --jsonl stdout carries nothing but the JSON lines.
    std::FILE* human = jsonl ? stderr : stdout;

    const std::string sequence_dir = camera ? "" : sequence_folder_of(a.str("frames"));
    try {
        refuse_outputs_over_inputs({{"--out", a.str("out")}, {"--visualize", a.str("visualize")}, {"--dump", a.str("dump")}},
                                   {{"--weights", weights},
                                    {"--frames", a.str("frames")},
                                    {"--frames", sequence_dir.empty() ? "" : sequence_dir + "/img"},
                                    {"--config", a.str("config")},
                                    {"--replay", a.str("replay")}});
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
    std::unique_ptr<FrameSource> source =
        camera ? open_camera_source(camera_options(a))
               : make_frame_source(sequence_dir.empty() ? a.str("frames") : sequence_dir + "/img", -1);
    const Box init = initial_box(a, sequence_dir, source->folder());
    std::fprintf(human, "source: %s\n", source->describe().c_str());
    std::fflush(human);

    TrackerOptions o = opt;
    o.keep_intermediates = a.has("dump");
    TrackingLoop tracker(ExotWeights::load(weights, precision), o);
    if (!tracker.exit_aware())
        std::fprintf(stderr, "exot track: note: the weights have no OOD head; tracking without exit-awareness\n");
    std::unique_ptr<ReferenceReplay> replay;
    if (a.has("replay")) replay = std::make_unique<ReferenceReplay>(a.str("replay"));
    std::unique_ptr<ControlChannel> control;
    if (a.has("control")) control = std::make_unique<ControlChannel>(a.str("control"));

    std::unique_ptr<ResultsWriter> results;
    if (a.has("out")) results = std::make_unique<ResultsWriter>(a.str("out"));
    std::unique_ptr<Visualizer> vis;
    std::vector<Box> truth;
    if (a.has("visualize")) {
        vis = std::make_unique<Visualizer>(a.str("visualize"), source->fps());
        // The ground truth is for the visualisation only: an unreadable file is reported and ignored.
        try {
            truth = read_ground_truth_beside(sequence_dir.empty() ? source->folder() : sequence_dir);
        } catch (const std::exception& e) {
            std::fprintf(human, "exot track: note: ignoring the ground truth: %s\n", e.what());
        }
    }
    // Every source ends cleanly on SIGINT / SIGTERM: the frame in progress finishes (its picture
    // complete), then the summary, the exit plot and the end record.
    std::signal(SIGINT, on_stop_signal);
    std::signal(SIGTERM, on_stop_signal);
    struct RestoreSignals {
        ~RestoreSignals() {
            std::signal(SIGINT, SIG_DFL);
            std::signal(SIGTERM, SIG_DFL);
        }
    } restore_signals;
    const double threshold = tracker.exit_decision().threshold();

    size_t count = 0;  // source frames given to the outputs (ground truth follows it)
    SourceTrackingCallbacks cb;
    cb.on_frame = [&](const FrameResult& r, const Image& img, const std::string& name, const FrameRecordContext& c) {
        if (results) results->write(r);
        if (jsonl) {
            FrameRecordContext ctx = c;
            ctx.camera = &metric;
            put_json_line(format_json_line(r, name, ctx));
            const std::string edge = format_edge_event(r, name, ctx);
            if (!edge.empty()) put_json_line(edge);
        }
        if (!quiet) {
            if (r.frame == 0) std::fprintf(human, "%s\n", frame_table_header());
            std::fprintf(human, "%s\n", format_frame_line(r).c_str());
        }
        if (vis) vis->add(img, r, count < truth.size() ? &truth[count] : nullptr, threshold);
        ++count;
    };
    cb.on_error = [&](const std::string& name, const std::string& message) {
        std::fprintf(stderr, "exot track: skipped a frame: %s\n", message.c_str());
        if (jsonl) put_json_line(format_event("frame_error", message, "\"name\":" + json_string(name)));
        ++count;  // the skipped frame had its ground-truth line
    };
    cb.on_control = [&](const ControlCommand& c, const std::string& error) {
        if (!error.empty()) {
            std::fprintf(stderr, "exot track: --control: '%s': %s\n", c.text.c_str(), error.c_str());
            if (jsonl) put_json_line(format_event("control_error", error, "\"command\":" + json_string(c.text)));
            return;
        }
        if (jsonl) {
            const char* kind = c.kind == ControlCommand::Init ? "init" : c.kind == ControlCommand::Reset ? "reset" : "quit";
            put_json_line(format_event(kind, "", "\"command\":" + json_string(c.text) +
                                                     (c.kind == ControlCommand::Init ? ",\"box\":" + box_json(c.box) : "")));
        }
    };
    SourceTrackingOptions run;
    run.max_frames = max_frames;
    run.stop = &g_stop;
    run.replay = replay.get();
    run.dump_dir = a.str("dump");
    run.skip_bad_frames = source->folder().empty() || a.flag("skip-bad-frames");
    run.control = control.get();
    SourceRunSummary summary;
    try {
        summary = track_source(tracker, *source, init, run, cb);
    } catch (const StdoutClosed&) {
        *stdout_ok = false;
        if (vis) try {
                vis->finish(threshold);
            } catch (...) {
            }
        throw;
    } catch (...) {
        // Keep what the run produced so far: the complete rows and the plot of the frames before
        // the failure (a failed write of the results discarded them already). A run that failed
        // on its first frame never started: an existing results file stays as it was.
        if (results && count > 0) try {
                results->commit();
            } catch (...) {
            }
        if (vis) try {
                vis->finish(threshold);
            } catch (...) {
            }
        throw;
    }
    if (results) results->commit();

    const double median = summary.ms.median_ms();
    std::fprintf(human, "tracked %zu frames (%zu after initialisation), median frame %.1f ms (%.1f fps), %d threads, %s",
                 summary.frames, summary.ms.count(), median, median > 0 ? 1000.0 / median : 0.0, num_threads(),
                 precision_name(precision));
    if (results) std::fprintf(human, " -> %s", a.str("out").c_str());
    std::fprintf(human, "\n");
    std::fprintf(human, "ended: %s; %ld frames skipped as unreadable, %ld dropped by the camera for fresher ones\n",
                 summary.end.c_str(), summary.frame_errors, summary.dropped);
    std::fprintf(human, "exit decision: epsilon %g, moving average over %d frames, exit below %g", tracker.epsilon(),
                 tracker.exit_decision().window(), threshold);
    if (tracker.exit_decision().frames_on() > 1 || tracker.exit_decision().frames_off() > 1)
        std::fprintf(human, " (up after %d frames, down after %d)", tracker.exit_decision().frames_on(),
                     tracker.exit_decision().frames_off());
    std::fprintf(human, "\n");
    if (vis) {
        const std::string plot = vis->finish(threshold);
        std::fprintf(human, "visualisation: %s, exit plot %s\n", a.str("visualize").c_str(), plot.c_str());
    }
    if (replay) {
        const ReplayStats& rs = replay->stats();
        std::fprintf(human,
                     "replay: %d/%d frames agree with the reference (box <= 2e-4 of the crop, conf and score <= 1e-4); "
                     "worst: box %.3g of the crop, conf %.3g, score %.3g\n",
                     rs.agree, rs.frames, rs.box_err, rs.conf_err, rs.score_err);
    }
    if (jsonl) {
        char extra[256];
        std::snprintf(extra, sizeof extra, "\"reason\":%s,\"frames\":%zu,\"tracked\":%zu,\"dropped\":%ld,\"frame_errors\":%ld",
                      json_string(summary.end).c_str(), summary.frames, summary.ms.count(), summary.dropped,
                      summary.frame_errors);
        put_json_line(format_event("end", "", extra));
    }
    std::fflush(human);
    const int sig = static_cast<int>(g_stop);
    if (sig && !source->live()) return 128 + sig;  // a file run cut short says so; a camera ends this way
    return 0;
}

}  // namespace

}  // namespace exot
