// `exot bench`: latency of the real tracker on real frames, per frame and per block, against
// this machine's FMA peak measured in the same run and the OpenBLAS baseline path
// (what is measured: bench/frame_bench.h; the tables: bench/bench_report.h).
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_report.h"
#include "bench/frame_bench.h"
#include "bench/parallel_trackers.h"
#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "tracker/cli/args.h"
#include "tracker/cli/commands.h"
#include "tracker/cli/tracker_options.h"
#include "tracker/io/frame_folder.h"
#include "tracker/io/image_codec.h"
#include "tracker/io/text_file.h"

namespace exot {
namespace {

const char* kBenchUsage =
    "usage: exot bench --weights W.exot [--frames DIR] [--threads N] [--frames-count N] [--json FILE]\n"
    "                  [--isa avx512|avxvnni|avx2|scalar] [--precision fp32|bf16|int8] [--no-baseline] [--nodes] [--trackers T]\n"
    "DIR defaults to data/demo_clip (the bundled clip); frames are cycled if N exceeds them.\n"
    "--no-baseline skips the OpenBLAS baseline run; --nodes prints every conv and GEMM node.\n"
    "--trackers T also measures T trackers side by side (1 thread each, one model) against one alone.";

}  // namespace

int cmd_bench(int argc, char** argv) {
    CliArgs a(argc, argv, {"weights", "frames", "threads", "frames-count", "json", "isa", "precision", "trackers"},
              {"help", "no-baseline", "nodes"});
    if (a.flag("help")) {
        std::puts(kBenchUsage);
        return 0;
    }
    const std::string weights_path = a.required("weights");
    const std::string dir = a.str("frames", "data/demo_clip");
    const int threads = a.integer("threads", default_threads(), 1, 256);
    const int count = a.integer("frames-count", 40, 1, 1000000);
    const int side_by_side = a.has("trackers") ? a.integer("trackers", 2, 2, 64) : 0;
    if (a.has("isa")) {
        Isa isa;
        if (!parse_isa(a.str("isa"), &isa)) throw UsageError("--isa must be avx512, avxvnni, avx2 or scalar");
        if (!set_isa_limit(isa)) throw UsageError(std::string("this CPU has no ") + a.str("isa"));
    }
    const Precision prec = precision_option(a);
    const std::string precision = precision_name(prec);
    set_num_threads(threads);
    const std::vector<std::string> paths = list_frames(dir);
    std::vector<Image> frames;
    for (const std::string& p : paths) frames.push_back(load_image(p));
    const Box init = read_init_file(dir);

    std::printf("exot bench: %s, %d threads, isa %s, precision %s, %d timed frames from %s\n", weights_path.c_str(),
                threads, isa_name(active_isa_level()), precision.c_str(), count, dir.c_str());
    const PeakGflops peak = measure_peak_gflops(threads, prec);
    std::printf("FMA peak (register-only loop, %d threads): avx512 %.1f GFLOP/s, avx2 %.1f GFLOP/s, "
                "avx512_bf16 vdpbf16ps %.1f GFLOP/s; int8 peak: vpdpbusd zmm %.1f GOP/s, vpdpbusd ymm %.1f GOP/s, "
                "vpmaddubsw %.1f GOP/s; using %.1f\n",
                threads, peak.avx512, peak.avx2, peak.bf16, peak.int8_avx512, peak.int8_avxvnni, peak.int8_avx2,
                peak.used);

    FrameBenchSettings settings;
    settings.weights_path = weights_path;
    settings.precision = prec;
    settings.threads = threads;
    settings.count = count;
    settings.baseline = !a.flag("no-baseline");
    const FrameBench b = run_frame_bench(settings, frames, init);
    std::fputs(format_bench_report(b, peak.used, a.flag("nodes")).c_str(), stdout);
    const ParallelTrackersFigures side =
        side_by_side ? measure_parallel_trackers(weights_path, prec, frames, init, side_by_side, count)
                     : ParallelTrackersFigures{};
    if (side.trackers) std::printf("\n%s\n", describe(side).c_str());

    if (a.has("json")) {
        write_text_file(a.str("json"), bench_json(b, peak, threads, prec, count, side));
        std::printf("\nwrote %s\n", a.str("json").c_str());
    }
    return 0;
}

}  // namespace exot
