// `exot bench`: latency of the real tracker on real frames, per frame and per block, against
// this machine's FMA peak measured in the same run.
//
// Measured, after warm-up, on the same frames:
//   - the exit-aware frame (search crop, network, OOD head, ODIN step, exit decision),
//   - the frame without the ODIN step (the OOD head's unperturbed forward still runs),
//   - the frame without the exit path at all (that minus the OOD head's forward),
//   - the template update (template crop and backbone),
// and, per block of the search graph, ms, GMAC and GFLOP/s as a fraction of the peak. Then the
// exit-aware frame again with every GEMM and convolution through OpenBLAS (+ im2col), the
// baseline path, so the speed-up per frame, block and node class is a ratio from one run.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "bench/openblas_baseline.h"
#include "engine/thread_pool.h"
#include "bench/fma_peak.h"
#include "tracker/cli/commands.h"
#include "tracker/cli/args.h"
#include "tracker/cli/tracker_options.h"
#include "tracker/core/exot_tracker.h"
#include "tracker/io/frame_folder.h"
#include "tracker/io/image_codec.h"

namespace exot {
namespace {

const char* kBenchUsage =
    "usage: exot bench --weights W.exot [--frames DIR] [--threads N] [--frames-count N] [--json FILE]\n"
    "                  [--isa avx512|avx2|scalar] [--precision fp32|bf16] [--no-baseline] [--nodes]\n"
    "DIR defaults to data/demo_clip (the bundled clip); frames are cycled if N exceeds them.\n"
    "--no-baseline skips the OpenBLAS baseline run; --nodes prints every conv and GEMM node.";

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

// One table row; base_ms < 0: no baseline figure.
void print_row(const std::string& name, double ms, double macs, double peak, double base_ms = -1) {
    const double gflops = ms > 0 ? 2.0 * macs / (ms * 1e6) : 0;
    std::printf("  %-20s %8.2f ms %8.3f GMAC %8.1f GFLOP/s %6.1f%%", name.c_str(), ms, macs / 1e9, gflops,
                peak > 0 ? 100.0 * gflops / peak : 0.0);
    if (base_ms > 0) std::printf(" %9.2f ms %7.2f", base_ms, ms / base_ms);
    std::printf("\n");
}

// The node class for the per-class table: convolutions, GEMMs (linear layers), the rest.
std::string class_of(const NodeStats& s) {
    if (s.kind == "conv" || s.kind == "gemm" || s.kind == "attention") return s.kind;
    return "other";
}

double mean_ms(const NodeStats& s) { return s.runs ? s.total_ms / double(s.runs) : 0; }

}  // namespace

int cmd_bench(int argc, char** argv) {
    CliArgs a(argc, argv, {"weights", "frames", "threads", "frames-count", "json", "isa", "precision"},
              {"help", "no-baseline", "nodes"});
    if (a.flag("help")) {
        std::puts(kBenchUsage);
        return 0;
    }
    const std::string weights_path = a.required("weights");
    const std::string dir = a.str("frames", "data/demo_clip");
    const int threads = a.integer("threads", default_threads(), 1, 256);
    const int count = a.integer("frames-count", 40, 1, 1000000);
    const std::string precision = a.str("precision", "fp32");
    Precision prec;
    if (!parse_precision(precision, &prec)) throw UsageError("--precision must be fp32 or bf16");
    if (a.has("isa")) {
        Isa isa;
        if (!parse_isa(a.str("isa"), &isa)) throw UsageError("--isa must be avx512, avx2 or scalar");
        if (!set_isa_limit(isa)) throw UsageError(std::string("this CPU has no ") + a.str("isa"));
    }
    require_precision(prec);
    set_num_threads(threads);
    const std::vector<std::string> paths = list_frames(dir);
    std::vector<Image> frames;
    for (const std::string& p : paths) frames.push_back(load_image(p));
    const Box init = read_init_file(dir);

    std::printf("exot bench: %s, %d threads, isa %s, precision %s, %d timed frames from %s\n", weights_path.c_str(),
                threads, isa_name(active_isa()), precision.c_str(), count, dir.c_str());
    const double peak512 = measure_fma_peak_gflops(Isa::Avx512, threads);
    const double peak2 = measure_fma_peak_gflops(Isa::Avx2, threads);
    const double peak_bf16 = measure_bf16_dot_peak_gflops(threads);
    // With bf16 the fraction of peak is taken against vdpbf16ps (about twice the fp32 FMA rate).
    const double peak = prec == Precision::Bf16 ? peak_bf16
                        : active_isa() == Isa::Avx512 ? peak512
                        : active_isa() == Isa::Avx2 ? peak2
                                                    : measure_fma_peak_gflops(Isa::Scalar, threads);
    std::printf("FMA peak (register-only loop, %d threads): avx512 %.1f GFLOP/s, avx2 %.1f GFLOP/s, "
                "avx512_bf16 vdpbf16ps %.1f GFLOP/s; using %.1f\n",
                threads, peak512, peak2, peak_bf16, peak);

    auto weights = ExotWeights::load(weights_path, prec);
    const GemmKernelSet* gemm_kernels = nullptr;   // ours; the baseline's for its run
    // One run over the frames; `odin` selects the exit-aware frame or the frame without the ODIN step.
    auto run = [&](bool odin, std::vector<double>* frame_ms, std::vector<double>* ood_ms, std::vector<double>* odin_ms,
                   std::vector<double>* tmpl_ms, std::vector<NodeStats>* nodes) {
        TrackerOptions opt;
        opt.odin = odin;
        opt.gemm_kernels = gemm_kernels;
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
        if (nodes) *nodes = tracker.network().search_graph().stats();
        // The template update on its own, several times (the loop above updates only every N frames).
        if (tmpl_ms)
            for (int i = 0; i < std::max(5, count / 4); ++i) {
                const FrameResult r = tracker.track_from(frames[1 % frames.size()], tracker.state(), true);
                tmpl_ms->push_back(r.template_ms);
            }
        return tracker.network().search_graph().total_macs();
    };

    std::vector<double> exit_ms, ood_ms, odin_ms, tmpl_ms, plain_ms, plain_ood_ms;
    std::vector<NodeStats> nodes;
    const double search_macs = run(true, &exit_ms, &ood_ms, &odin_ms, &tmpl_ms, &nodes);
    run(false, &plain_ms, &plain_ood_ms, nullptr, nullptr, nullptr);

    // The same exit-aware frames through the baseline path.
    std::vector<double> base_ms, base_ood_ms, base_odin_ms, base_tmpl_ms;
    std::vector<NodeStats> base_nodes;
    std::string baseline_note;
    if (a.flag("no-baseline")) {
        baseline_note = "not run (--no-baseline)";
    } else if (!openblas_baseline_available()) {
        baseline_note = "unavailable (this build has no OpenBLAS)";
    } else {
        // The baseline is fp32 sgemm: it runs on fp32 weights whatever --precision says.
        if (prec != Precision::Fp32) weights = ExotWeights::load(weights_path);
        ScopedOpenBlasBaseline baseline(threads);
        baseline_note = baseline.description();
        gemm_kernels = &baseline.kernels();
        run(true, &base_ms, &base_ood_ms, &base_odin_ms, &base_tmpl_ms, &base_nodes);
    }
    const bool have_base = !base_ms.empty() && base_nodes.size() == nodes.size();
    auto group = [](const std::vector<NodeStats>& v, std::string (*key)(const NodeStats&)) {
        std::map<std::string, BlockRow> m;
        for (const NodeStats& s : v) {
            BlockRow& b = m[key(s)];
            b.ms += mean_ms(s);
            b.macs += s.macs;
        }
        return m;
    };
    auto block_key = [](const NodeStats& s) { return block_of(s.name); };
    const std::map<std::string, BlockRow> blocks = group(nodes, block_key), base_blocks = group(base_nodes, block_key);
    const std::map<std::string, BlockRow> classes = group(nodes, class_of), base_classes = group(base_nodes, class_of);
    auto base_of = [&](const std::map<std::string, BlockRow>& m, const std::string& k) {
        auto it = m.find(k);
        return have_base && it != m.end() ? it->second.ms : -1.0;
    };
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

    const Percentiles pb = percentiles(base_ms), pbt = percentiles(base_tmpl_ms);
    std::printf("\nbaseline path (OpenBLAS cblas_sgemm + im2col for every conv and GEMM): %s\n", baseline_note.c_str());
    if (have_base)
        std::printf("baseline exit-aware frame: p50 %.2f ms, p90 %.2f ms; ours/baseline %.3f (speed-up %.2fx)\n", pb.p50,
                    pb.p90, pe.p50 / pb.p50, pb.p50 / pe.p50);

    std::printf("\nper block (exit-aware run, mean per frame)%s\n",
                have_base ? "                                           baseline  ours/base" : "");
    const char* order[] = {"backbone stem", "backbone layer1", "backbone layer2", "backbone layer3", "bottleneck 1x1",
                           "encoder", "decoder", "corner head", "confidence head", "other"};
    for (const char* n : order) {
        auto it = blocks.find(n);
        if (it != blocks.end()) print_row(n, it->second.ms, it->second.macs, peak, base_of(base_blocks, n));
    }
    auto mean = [](const std::vector<double>& v) {
        double m = 0;
        for (double x : v) m += x / double(v.size());
        return m;
    };
    const double mean_ood = mean(ood_ms), mean_odin = mean(odin_ms);
    if (ood_macs > 0) {
        print_row("OOD head forward", mean_ood, ood_macs, peak, have_base ? mean(base_ood_ms) : -1);
        print_row("ODIN step", mean_odin, 2 * ood_macs, peak, have_base ? mean(base_odin_ms) : -1);
    }
    print_row("template update", pt.p50, tmpl_macs, peak, have_base ? pbt.p50 : -1);

    std::printf("\nper node class (search graph, mean per frame)\n");
    for (const auto& [k, row] : classes) print_row(k, row.ms, row.macs, peak, base_of(base_classes, k));
    if (have_base) {
        int faster = 0, total = 0;
        for (size_t i = 0; i < nodes.size(); ++i) {
            if (nodes[i].kind != "conv" && nodes[i].kind != "gemm") continue;
            ++total;
            faster += mean_ms(nodes[i]) < mean_ms(base_nodes[i]);
        }
        std::printf("ours faster than the baseline on %d of %d conv/GEMM nodes\n", faster, total);
    }
    if (a.flag("nodes")) {
        std::printf("\nconv and GEMM nodes (search graph, mean per frame)\n");
        for (size_t i = 0; i < nodes.size(); ++i)
            if (nodes[i].kind == "conv" || nodes[i].kind == "gemm")
                print_row(nodes[i].name, mean_ms(nodes[i]), nodes[i].macs, peak, have_base ? mean_ms(base_nodes[i]) : -1);
    }

    if (a.has("json")) {
        std::ofstream j(a.str("json"));
        if (!j) throw std::runtime_error(a.str("json") + ": cannot write");
        j << "{\n  \"frame_ms_p50\": " << pe.p50 << ",\n  \"frame_ms_p90\": " << pe.p90 << ",\n  \"frame_ms_p99\": "
          << pe.p99 << ",\n  \"frame_no_ood_ms_p50\": " << px.p50 << ",\n  \"frame_no_odin_ms_p50\": " << pn.p50
          << ",\n  \"template_ms_p50\": " << pt.p50 << ",\n  \"ood_head_ms_p50\": " << po.p50
          << ",\n  \"odin_step_ms_p50\": " << pd.p50 << ",\n  \"peak_gflops\": " << peak
          << ",\n  \"peak_gflops_avx512\": " << peak512 << ",\n  \"peak_gflops_avx2\": " << peak2 << ",\n  \"peak_gflops_bf16\": " << peak_bf16
          << ",\n  \"frame_gmac\": " << exit_macs / 1e9 << ",\n  \"frame_gflops\": " << frame_gflops
          << ",\n  \"threads\": " << threads << ",\n  \"precision\": \"" << precision << "\",\n  \"isa\": \""
          << isa_name(active_isa()) << "\",\n  \"frames\": " << count;
        j << ",\n  \"baseline\": \"" << baseline_note << "\",\n  \"baseline_frame_ms_p50\": ";
        if (have_base) j << pb.p50;
        else j << "null";
        j << ",\n  \"blocks\": [";
        bool first = true;
        for (const char* n : order) {
            auto it = blocks.find(n);
            if (it == blocks.end()) continue;
            j << (first ? "\n" : ",\n") << "    {\"block\": \"" << n << "\", \"ms\": " << it->second.ms
              << ", \"gmac\": " << it->second.macs / 1e9 << ", \"baseline_ms\": ";
            const double b = base_of(base_blocks, n);
            if (b > 0) j << b;
            else j << "null";
            j << "}";
            first = false;
        }
        j << "\n  ]\n}\n";
        std::printf("\nwrote %s\n", a.str("json").c_str());
    }
    return 0;
}

}  // namespace exot
