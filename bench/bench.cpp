// `exot bench`: latency of the real tracker on real frames, per frame and per block, against
// this machine's FMA peak measured in the same run.
//
// Measured, after warm-up, on the same frames:
//   - the exit-aware frame (search crop, network, OOD head, ODIN step, exit decision),
//   - the frame without the ODIN step (the OOD head's unperturbed forward still runs),
//   - the frame without the exit path at all (that minus the OOD head's forward),
//   - the template update (template crop and backbone),
// and, per block of the search graph, ms, GMAC and GFLOP/s as a fraction of the peak.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/fma_peak.h"
#include "tracker/cli.h"
#include "tracker/cli_args.h"
#include "tracker/cli_common.h"
#include "tracker/exot_tracker.h"
#include "tracker/frame_folder.h"

namespace exot {
namespace {

const char* kBenchUsage =
    "usage: exot bench --weights W.exot [--frames DIR] [--threads N] [--frames-count N] [--json FILE]\n"
    "                  [--isa avx512|avx2|scalar]\n"
    "DIR defaults to data/demo_clip (the bundled clip); frames are cycled if N exceeds them.";

struct Percentiles {
    double p50 = 0, p90 = 0, p99 = 0;
};

Percentiles percentiles(std::vector<double> v) {
    Percentiles p;
    if (v.empty()) return p;
    std::sort(v.begin(), v.end());
    auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<size_t>(q * double(v.size() - 1) + 0.5))]; };
    p.p50 = at(0.5);
    p.p90 = at(0.9);
    p.p99 = at(0.99);
    return p;
}

// The block a node belongs to, from its name ("search.layer2.3.conv1" -> "backbone layer2").
std::string block_of(const std::string& node) {
    auto starts = [&](const char* p) { return node.rfind(p, 0) == 0; };
    if (starts("search.layer1")) return "backbone layer1";
    if (starts("search.layer2")) return "backbone layer2";
    if (starts("search.layer3")) return "backbone layer3";
    if (starts("search.stem") || starts("search.maxpool")) return "backbone stem";
    if (starts("search.bottleneck")) return "bottleneck 1x1";
    if (starts("encoder.")) return "encoder";
    if (starts("decoder.")) return "decoder";
    if (starts("corner")) return "corner head";
    if (starts("cls_head")) return "confidence head";
    return "other";
}

struct BlockRow {
    double ms = 0, macs = 0;
};

void print_row(const std::string& name, double ms, double macs, double peak) {
    const double gflops = ms > 0 ? 2.0 * macs / (ms * 1e6) : 0;
    std::printf("  %-20s %8.2f ms %8.3f GMAC %8.1f GFLOP/s %6.1f%%\n", name.c_str(), ms, macs / 1e9, gflops,
                peak > 0 ? 100.0 * gflops / peak : 0.0);
}

}  // namespace

int cmd_bench(int argc, char** argv) {
    CliArgs a(argc, argv, {"weights", "frames", "threads", "frames-count", "json", "isa", "precision"}, {"help"});
    if (a.flag("help")) {
        std::puts(kBenchUsage);
        return 0;
    }
    const std::string weights_path = a.required("weights");
    const std::string dir = a.str("frames", "data/demo_clip");
    const int threads = a.integer("threads", default_threads(), 1, 256);
    const int count = a.integer("frames-count", 40, 1, 1000000);
    const std::string precision = a.str("precision", "fp32");
    if (precision != "fp32") throw UsageError("--precision: only fp32 is available in this build");
    if (a.has("isa")) {
        Isa isa;
        if (!parse_isa(a.str("isa"), &isa)) throw UsageError("--isa must be avx512, avx2 or scalar");
        if (!set_isa_limit(isa)) throw UsageError(std::string("this CPU has no ") + a.str("isa"));
    }
    set_num_threads(threads);
    const std::vector<std::string> paths = list_frames(dir);
    std::vector<Image> frames;
    for (const std::string& p : paths) frames.push_back(load_frame(p));
    const Box init = read_init_file(dir);

    std::printf("exot bench: %s, %d threads, isa %s, precision %s, %d timed frames from %s\n", weights_path.c_str(),
                threads, isa_name(active_isa()), precision.c_str(), count, dir.c_str());
    const double peak512 = measure_fma_peak_gflops(Isa::Avx512, threads);
    const double peak2 = measure_fma_peak_gflops(Isa::Avx2, threads);
    const double peak = active_isa() == Isa::Avx512 ? peak512 : active_isa() == Isa::Avx2 ? peak2
                                                                                           : measure_fma_peak_gflops(Isa::Scalar, threads);
    std::printf("FMA peak (register-only loop, %d threads): avx512 %.1f GFLOP/s, avx2 %.1f GFLOP/s; using %.1f\n",
                threads, peak512, peak2, peak);

    auto weights = ExotWeights::load(weights_path);
    // One run over the frames; `odin` selects the exit-aware frame or the frame without the ODIN step.
    auto run = [&](bool odin, std::vector<double>* frame_ms, std::vector<double>* ood_ms, std::vector<double>* odin_ms,
                   std::vector<double>* tmpl_ms, std::map<std::string, BlockRow>* blocks) {
        TrackerOptions opt;
        opt.odin = odin;
        ExotTracker tracker(weights, opt);
        tracker.initialize(frames[0], init);
        const int warm = 3;
        for (int i = 0; i < warm + count; ++i) {
            if (i == warm) tracker.network().search_graph().reset_stats();
            const Image& img = frames[1 + static_cast<size_t>(i) % (frames.size() > 1 ? frames.size() - 1 : 1)];
            const FrameResult r = tracker.track(img);
            if (i < warm) continue;
            frame_ms->push_back(r.ms - r.template_ms);
            if (ood_ms) ood_ms->push_back(r.ood_ms);
            if (odin_ms) odin_ms->push_back(r.odin_ms);
            if (tmpl_ms && r.template_updated) tmpl_ms->push_back(r.template_ms);
        }
        if (blocks)
            for (const NodeStats& s : tracker.network().search_graph().stats()) {
                BlockRow& b = (*blocks)[block_of(s.name)];
                b.ms += s.runs ? s.total_ms / double(s.runs) : 0;
                b.macs += s.macs;
            }
        // The template update on its own, several times (the loop above updates only every N frames).
        if (tmpl_ms)
            for (int i = 0; i < std::max(5, count / 4); ++i) {
                const FrameResult r = tracker.track_from(frames[1 % frames.size()], tracker.state(), true);
                tmpl_ms->push_back(r.template_ms);
            }
        return tracker.network().search_graph().total_macs();
    };

    std::vector<double> exit_ms, ood_ms, odin_ms, tmpl_ms, plain_ms, plain_ood_ms;
    std::map<std::string, BlockRow> blocks;
    const double search_macs = run(true, &exit_ms, &ood_ms, &odin_ms, &tmpl_ms, &blocks);
    run(false, &plain_ms, &plain_ood_ms, nullptr, nullptr, nullptr);
    std::vector<double> no_exit_ms;
    for (size_t i = 0; i < plain_ms.size(); ++i) no_exit_ms.push_back(plain_ms[i] - plain_ood_ms[i]);

    ExotNetwork probe(weights);  // MAC counts of the OOD head and the template graph
    const double ood_macs = probe.ood_head() ? probe.ood_head()->graph().total_macs() : 0;
    const double tmpl_macs = probe.template_graph().total_macs();
    // The ODIN step: the input gradient (about one head forward) plus the head's re-run.
    const double exit_macs = search_macs + 3 * ood_macs;

    const Percentiles pe = percentiles(exit_ms), pn = percentiles(plain_ms), px = percentiles(no_exit_ms),
                      pt = percentiles(tmpl_ms), po = percentiles(ood_ms), pd = percentiles(odin_ms);
    std::printf("\n%-34s %8s %8s %8s %8s\n", "latency (ms)", "p50", "p90", "p99", "fps");
    auto line = [](const char* n, const Percentiles& p) {
        std::printf("%-34s %8.2f %8.2f %8.2f %8.1f\n", n, p.p50, p.p90, p.p99, p.p50 > 0 ? 1000.0 / p.p50 : 0.0);
    };
    line("exit-aware frame", pe);
    line("frame without the ODIN step", pn);
    line("frame without the exit path", px);
    line("template update", pt);
    line("  OOD head forward", po);
    line("  ODIN step (grad + perturb + rerun)", pd);
    const double frame_gflops = pe.p50 > 0 ? 2.0 * exit_macs / (pe.p50 * 1e6) : 0;
    std::printf("exit-aware frame: %.2f GMAC, %.1f GFLOP/s = %.1f%% of peak; ODIN overhead %.1f%% of the frame "
                "without it; jitter p99/p50 %.2f\n",
                exit_macs / 1e9, frame_gflops, peak > 0 ? 100 * frame_gflops / peak : 0,
                pn.p50 > 0 ? 100.0 * (pe.p50 - pn.p50) / pn.p50 : 0, pe.p50 > 0 ? pe.p99 / pe.p50 : 0);

    std::printf("\nper block (exit-aware run, mean per frame)\n");
    const char* order[] = {"backbone stem", "backbone layer1", "backbone layer2", "backbone layer3", "bottleneck 1x1",
                           "encoder", "decoder", "corner head", "confidence head", "other"};
    for (const char* n : order) {
        auto it = blocks.find(n);
        if (it != blocks.end()) print_row(n, it->second.ms, it->second.macs, peak);
    }
    double mean_ood = 0, mean_odin = 0;
    for (double v : ood_ms) mean_ood += v / double(ood_ms.size());
    for (double v : odin_ms) mean_odin += v / double(odin_ms.size());
    if (ood_macs > 0) {
        print_row("OOD head forward", mean_ood, ood_macs, peak);
        print_row("ODIN step", mean_odin, 2 * ood_macs, peak);
    }
    print_row("template update", pt.p50, tmpl_macs, peak);

    if (a.has("json")) {
        std::ofstream j(a.str("json"));
        if (!j) throw std::runtime_error(a.str("json") + ": cannot write");
        j << "{\n  \"frame_ms_p50\": " << pe.p50 << ",\n  \"frame_ms_p90\": " << pe.p90 << ",\n  \"frame_ms_p99\": "
          << pe.p99 << ",\n  \"frame_no_ood_ms_p50\": " << px.p50 << ",\n  \"frame_no_odin_ms_p50\": " << pn.p50
          << ",\n  \"template_ms_p50\": " << pt.p50 << ",\n  \"ood_head_ms_p50\": " << po.p50
          << ",\n  \"odin_step_ms_p50\": " << pd.p50 << ",\n  \"peak_gflops\": " << peak
          << ",\n  \"peak_gflops_avx512\": " << peak512 << ",\n  \"peak_gflops_avx2\": " << peak2
          << ",\n  \"frame_gmac\": " << exit_macs / 1e9 << ",\n  \"frame_gflops\": " << frame_gflops
          << ",\n  \"threads\": " << threads << ",\n  \"precision\": \"" << precision << "\",\n  \"isa\": \""
          << isa_name(active_isa()) << "\",\n  \"frames\": " << count << "\n}\n";
        std::printf("\nwrote %s\n", a.str("json").c_str());
    }
    return 0;
}

}  // namespace exot
