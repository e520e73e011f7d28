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
#include "tracker/io/atomic_file.h"
#include "tracker/io/frame_folder.h"
#include "tracker/io/output_paths.h"
#include "tracker/io/image_codec.h"
#include "tracker/io/text_file.h"

namespace exot {
namespace {

const char* kBenchUsage =
    "usage: exot bench --weights W.exot [--frames DIR] [--threads N] [--frames-count N] [--json FILE]\n"
    "                  [--isa avx512|avxvnni|avx2|scalar] [--precision fp32|bf16|fp32-fast|bf16-fast|int8]\n"
    "                  [--no-baseline] [--no-twin] [--contend] [--nodes] [--trackers T]\n"
    "DIR defaults to data/demo_clip (the bundled clip); frames are cycled if N exceeds them.\n"
    "--no-baseline skips the OpenBLAS baseline run; --nodes prints every conv and GEMM node.\n"
    "The exit-aware frame is also timed with the other 3x3 convolution algorithm (fp32 <-> fp32-fast,\n"
    "bf16 <-> bf16-fast: direct against Winograd; int8 against fp32 on the same ISA level) unless --no-twin.\n"
    "--contend also times it while a spinning thread keeps one core busy, and prints the ratio.\n"
    "--trackers T also measures T trackers side by side (1 thread each, one model) against one alone.\n"
    "Progress goes to stderr; the FMA peak is measured before and after the frames, with a warning\n"
    "when the two differ by more than 10% or the frame beats the peak counting the products it executed.\n"
    "--weights W.exot  the model; --frames DIR  PNG/JPEG frames to run (default data/demo_clip);\n"
    "--frames-count N  frames measured after the warm-up (default 40); --threads N  threads of the\n"
    "network (default: the hardware threads); --json FILE  the figures as JSON; --isa  the kernels'\n"
    "instruction set (default: the best this CPU has, or EXOT_ISA); --precision  the\n"
    "network's arithmetic (bf16 and bf16-fast need AVX512_BF16; the -fast ones use Winograd; int8 needs\n"
    "AVX512_VNNI at isa avx512, and its fraction of peak is taken against the int8 peak loop of its level).";

}  // namespace

int cmd_bench(int argc, char** argv) {
    CliArgs a(argc, argv, {"weights", "frames", "threads", "frames-count", "json", "isa", "precision", "trackers"},
              {"help", "no-baseline", "nodes", "no-twin", "contend"});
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
    // Checked before the minutes of measuring, not after.
    if (a.has("json")) {
        try {
            refuse_outputs_over_inputs({{"--json", a.str("json")}}, {{"--weights", weights_path}, {"--frames", dir}});
        } catch (const std::invalid_argument& e) {
            throw UsageError(e.what());
        }
        require_regular_or_absent(a.str("json"));
    }
    set_num_threads(threads);
    const std::vector<std::string> paths = list_frames(dir);
    std::vector<Image> frames;
    for (const std::string& p : paths) frames.push_back(load_image(p));
    const Box init = read_init_file(dir);

    std::printf("exot bench: %s, %d threads, isa %s, precision %s, %d timed frames from %s\n", weights_path.c_str(),
                threads, isa_name(active_isa_level()), precision.c_str(), count, dir.c_str());
    std::fprintf(stderr, "exot bench: measuring the FMA peak\n");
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
    settings.twin = !a.flag("no-twin") && (!precision_is_bf16(winograd_twin(prec)) || bf16_available());
    settings.contend = a.flag("contend");
    const FrameBench b = run_frame_bench(settings, frames, init);
    std::fprintf(stderr, "exot bench: measuring the FMA peak again\n");
    const double peak_after = measure_peak_gflops(threads, prec).used;
    std::fputs(format_bench_report(b, peak.used, a.flag("nodes")).c_str(), stdout);
    std::printf("\nFMA peak of this precision: %.1f GFLOP/s before the frames, %.1f after\n", peak.used, peak_after);
    const BenchChecks checks = check_bench(b, peak.used, peak_after);
    for (const std::string& n : checks.notes) std::printf("note: %s\n", n.c_str());
    for (const std::string& w : checks.warnings) {
        std::printf("warning: %s\n", w.c_str());
        std::fprintf(stderr, "exot bench: warning: %s\n", w.c_str());
    }
    const ParallelTrackersFigures side =
        side_by_side ? measure_parallel_trackers(weights_path, prec, frames, init, side_by_side, count)
                     : ParallelTrackersFigures{};
    if (side.trackers) std::printf("\n%s\n", describe(side).c_str());

    if (a.has("json")) {
        write_text_file(a.str("json"), bench_json(b, peak, threads, prec, count, side, peak_after, checks));
        std::printf("\nwrote %s\n", a.str("json").c_str());
    }
    return 0;
}

}  // namespace exot
