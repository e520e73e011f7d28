// `exot track`: follow the target through a folder of frames, a video file or a camera, and
// write results.tsv, JSON lines on stdout, and/or annotated frames with the exit plot.
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <memory>
#include <vector>

#include "engine/thread_pool.h"
#include "tracker/cli/commands.h"
#include "tracker/cli/args.h"
#include "tracker/cli/tracker_options.h"
#include "tracker/eval/dataset.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/io/frame_source.h"
#include "tracker/io/results_json.h"
#include "tracker/io/results_table.h"
#include "tracker/io/source_tracking.h"
#include "tracker/viz/visualize.h"

namespace exot {
namespace {

const char* kTrackUsage =
    "usage: exot track --weights W.exot (--frames DIR|VIDEO | --camera N) [--init x,y,w,h]\n"
    "                  [--out results.tsv] [--jsonl] [--visualize OUT_DIR|OUT.mp4|OUT.avi] [--max-frames N]\n"
    "                  [--threads N] [--epsilon E] [--exit-window W] [--exit-threshold PHI] [--exit-hold 0|1]\n"
    "                  [--no-odin]\n"
    "                  [--config OPTIONS.txt] [--dump DIR] [--replay REF.tsv] [--precision fp32|bf16|int8] [--quiet]\n"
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
    "fp32 sums (AVX512_BF16 only; an error elsewhere); --precision int8 quantises their weights per\n"
    "output channel and their inputs per row at run time, with int32 sums (AVX512_VNNI, AVX-VNNI, AVX2\n"
    "or portable kernels, see README, Precision); fp32, the default, is the parity mode.";

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_interrupt(int) { g_stop = 1; }

}  // namespace

int cmd_track(int argc, char** argv) {
    CliArgs a(argc, argv,
              {"weights", "frames", "camera", "init", "out", "visualize", "max-frames", "threads", "epsilon",
               "exit-window", "exit-threshold", "exit-hold", "dump", "replay", "config", "precision"},
              {"no-odin", "quiet", "jsonl", "help"});
    if (a.flag("help")) {
        std::puts(kTrackUsage);
        return 0;
    }
    const std::string weights = a.required("weights");
    const Precision precision = precision_option(a);   // before opening the source
    if (a.has("frames") == a.has("camera")) throw UsageError("give exactly one of --frames DIR|VIDEO and --camera N");
    const bool jsonl = a.flag("jsonl");
    if (!a.has("out") && !jsonl && !a.has("visualize"))
        throw UsageError("nothing to write: give --out results.tsv, --jsonl and/or --visualize OUT");
    const int camera = a.has("camera") ? a.integer("camera", 0, 0, 1 << 20) : -1;
    const int max_frames = a.integer("max-frames", -1, 1, 1 << 30);
    const TrackerOptions opt = tracker_options(a);
    set_num_threads(a.integer("threads", default_threads(), 1, 256));
    const bool quiet = a.flag("quiet");
    // With --jsonl stdout carries nothing but the JSON lines.
    std::FILE* human = jsonl ? stderr : stdout;

    const std::string sequence_dir = camera < 0 ? sequence_folder_of(a.str("frames")) : "";
    std::unique_ptr<FrameSource> source =
        make_frame_source(sequence_dir.empty() ? a.str("frames") : sequence_dir + "/img", camera);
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
    if (source->live()) std::signal(SIGINT, on_interrupt);

    size_t count = 0;
    auto emit = [&](const FrameResult& r, const Image& img, const std::string& name) {
        if (results) results->write(r);
        if (jsonl) {
            std::fputs(format_json_line(r, img.width, img.height, name).c_str(), stdout);
            std::fputc('\n', stdout);
            std::fflush(stdout);
        }
        if (!quiet) {
            if (r.frame == 0) std::fprintf(human, "%s\n", frame_table_header());
            std::fprintf(human, "%s\n", format_frame_line(r).c_str());
        }
        if (vis) vis->add(img, r, count < truth.size() ? &truth[count] : nullptr);
        ++count;
    };
    SourceTrackingOptions run;
    run.max_frames = max_frames;
    run.stop = &g_stop;
    run.replay = replay.get();
    run.dump_dir = a.str("dump");
    std::vector<double> ms;
    try {
        ms = track_source(tracker, *source, init, run, emit);
    } catch (...) {
        // Keep what the run produced so far: the plot of the frames before the failure.
        if (vis) try {
                vis->finish(tracker.exit_decision().threshold());
            } catch (...) {
            }
        throw;
    }
    if (source->live()) std::signal(SIGINT, SIG_DFL);

    std::sort(ms.begin(), ms.end());
    const double median = ms.empty() ? 0 : ms[ms.size() / 2];
    std::fprintf(human, "tracked %zu frames (%zu after initialisation), median frame %.1f ms (%.1f fps), %d threads, %s",
                 count, ms.size(), median, median > 0 ? 1000.0 / median : 0.0, num_threads(), precision_name(precision));
    if (results) std::fprintf(human, " -> %s", a.str("out").c_str());
    std::fprintf(human, "\n");
    std::fprintf(human, "exit decision: epsilon %g, moving average over %d frames, exit below %g\n", tracker.epsilon(),
                 tracker.exit_decision().window(), tracker.exit_decision().threshold());
    if (vis) {
        const std::string plot = vis->finish(tracker.exit_decision().threshold());
        std::fprintf(human, "visualisation: %s, exit plot %s\n", a.str("visualize").c_str(), plot.c_str());
    }
    if (replay) {
        const ReplayStats& rs = replay->stats();
        std::fprintf(human,
                     "replay: %d/%d frames agree with the reference (box <= 2e-4 of the crop, conf and score <= 1e-4); "
                     "worst: box %.3g of the crop, conf %.3g, score %.3g\n",
                     rs.agree, rs.frames, rs.box_err, rs.conf_err, rs.score_err);
    }
    return 0;
}

}  // namespace exot
