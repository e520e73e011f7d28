#include "bench/bench_report.h"

#include <cstdarg>
#include <cstdio>
#include <map>
#include <vector>

#include "engine/cpu_features.h"
#include "tracker/io/json_writer.h"

namespace exot {
namespace {

// printf onto the end of `out`.
__attribute__((format(printf, 2, 3))) void appendf(std::string& out, const char* fmt, ...) {
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    const int n = std::vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (n < 0) return;
    if (static_cast<size_t>(n) < sizeof buf) {
        out += buf;
        return;
    }
    std::vector<char> big(static_cast<size_t>(n) + 1);
    va_start(ap, fmt);
    std::vsnprintf(big.data(), big.size(), fmt, ap);
    va_end(ap);
    out += big.data();
}

struct BlockRow {
    double ms = 0, macs = 0;
};

// One table row; base_ms < 0: no baseline figure.
void row(std::string& out, const std::string& name, double ms, double macs, double peak, double base_ms = -1) {
    const double gflops = ms > 0 ? 2.0 * macs / (ms * 1e6) : 0;
    appendf(out, "  %-20s %8.2f ms %8.3f GMAC %8.1f GFLOP/s %6.1f%%", name.c_str(), ms, macs / 1e9, gflops,
            peak > 0 ? 100.0 * gflops / peak : 0.0);
    if (base_ms > 0) appendf(out, " %9.2f ms %7.2f", base_ms, ms / base_ms);
    out += "\n";
}

// The node class for the per-class table: convolutions, GEMMs (linear layers), the rest.
std::string class_of(const NodeStats& s) {
    if (s.kind == "conv" || s.kind == "gemm" || s.kind == "attention") return s.kind;
    return "other";
}

std::string block_key(const NodeStats& s) { return block_of(s.name); }

double mean_ms(const NodeStats& s) { return s.runs ? s.total_ms / double(s.runs) : 0; }

double mean(const std::vector<double>& v) {
    double m = 0;
    for (double x : v) m += x / double(v.size());
    return m;
}

std::map<std::string, BlockRow> group(const std::vector<NodeStats>& v, std::string (*key)(const NodeStats&)) {
    std::map<std::string, BlockRow> m;
    for (const NodeStats& s : v) {
        BlockRow& b = m[key(s)];
        b.ms += mean_ms(s);
        b.macs += s.macs;
    }
    return m;
}

// The baseline's ms of group `k`, or -1 without a baseline.
double base_of(const FrameBench& b, const std::map<std::string, BlockRow>& m, const std::string& k) {
    auto it = m.find(k);
    return b.have_baseline && it != m.end() ? it->second.ms : -1.0;
}

const char* const kBlockOrder[] = {"backbone stem", "backbone layer1", "backbone layer2", "backbone layer3",
                                   "bottleneck 1x1", "encoder", "decoder", "corner head", "confidence head", "other"};

double frame_gflops(const FrameBench& b) {
    const Percentiles pe = percentiles(b.exit_aware.frame_ms);
    return pe.p50 > 0 ? 2.0 * b.exit_macs / (pe.p50 * 1e6) : 0;
}

}  // namespace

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

std::string format_bench_report(const FrameBench& b, double peak, bool per_node) {
    const FrameTimings &ex = b.exit_aware, &base = b.baseline;
    const std::vector<NodeStats>& nodes = ex.nodes;
    const bool have_base = b.have_baseline;
    std::string o;
    const Percentiles pe = percentiles(ex.frame_ms), pn = percentiles(b.no_odin.frame_ms),
                      px = percentiles(b.no_exit_ms), pt = percentiles(ex.template_ms), po = percentiles(ex.ood_ms),
                      pd = percentiles(ex.odin_ms);
    appendf(o, "\n%-34s %8s %8s %8s %8s\n", "latency (ms)", "p50", "p90", "p99", "fps");
    auto line = [&](const char* n, const Percentiles& p) {
        appendf(o, "%-34s %8.2f %8.2f %8.2f %8.1f\n", n, p.p50, p.p90, p.p99, p.p50 > 0 ? 1000.0 / p.p50 : 0.0);
    };
    line("exit-aware frame", pe);
    line("frame without the ODIN step", pn);
    line("frame without the exit path", px);
    line("template update", pt);
    line("  OOD head forward", po);
    line("  ODIN step (grad + perturb + rerun)", pd);
    const double gflops = frame_gflops(b);
    appendf(o,
            "exit-aware frame: %.2f GMAC, %.1f GFLOP/s = %.1f%% of peak; ODIN overhead %.1f%% of the frame "
            "without it; jitter p99/p50 %.2f\n",
            b.exit_macs / 1e9, gflops, peak > 0 ? 100 * gflops / peak : 0,
            pn.p50 > 0 ? 100.0 * (pe.p50 - pn.p50) / pn.p50 : 0, pe.p50 > 0 ? pe.p99 / pe.p50 : 0);

    const Percentiles pb = percentiles(base.frame_ms), pbt = percentiles(base.template_ms);
    appendf(o, "\nbaseline path (OpenBLAS cblas_sgemm + im2col for every conv and GEMM): %s\n",
            b.baseline_note.c_str());
    if (have_base)
        appendf(o, "baseline exit-aware frame: p50 %.2f ms, p90 %.2f ms; ours/baseline %.3f (speed-up %.2fx)\n",
                pb.p50, pb.p90, pe.p50 / pb.p50, pb.p50 / pe.p50);

    const std::map<std::string, BlockRow> blocks = group(nodes, block_key), base_blocks = group(base.nodes, block_key);
    const std::map<std::string, BlockRow> classes = group(nodes, class_of), base_classes = group(base.nodes, class_of);
    appendf(o, "\nper block (exit-aware run, mean per frame)%s\n",
            have_base ? "                                           baseline  ours/base" : "");
    for (const char* n : kBlockOrder) {
        auto it = blocks.find(n);
        if (it != blocks.end()) row(o, n, it->second.ms, it->second.macs, peak, base_of(b, base_blocks, n));
    }
    if (b.ood_macs > 0) {
        row(o, "OOD head forward", mean(ex.ood_ms), b.ood_macs, peak, have_base ? mean(base.ood_ms) : -1);
        row(o, "ODIN step", mean(ex.odin_ms), 2 * b.ood_macs, peak, have_base ? mean(base.odin_ms) : -1);
    }
    row(o, "template update", pt.p50, b.template_macs, peak, have_base ? pbt.p50 : -1);

    o += "\nper node class (search graph, mean per frame)\n";
    for (const auto& [k, r] : classes) row(o, k, r.ms, r.macs, peak, base_of(b, base_classes, k));
    if (have_base) {
        int faster = 0, total = 0;
        for (size_t i = 0; i < nodes.size(); ++i) {
            if (nodes[i].kind != "conv" && nodes[i].kind != "gemm") continue;
            ++total;
            faster += mean_ms(nodes[i]) < mean_ms(base.nodes[i]);
        }
        appendf(o, "ours faster than the baseline on %d of %d conv/GEMM nodes\n", faster, total);
    }
    if (per_node) {
        o += "\nconv and GEMM nodes (search graph, mean per frame)\n";
        for (size_t i = 0; i < nodes.size(); ++i)
            if (nodes[i].kind == "conv" || nodes[i].kind == "gemm")
                row(o, nodes[i].name, mean_ms(nodes[i]), nodes[i].macs, peak,
                    have_base ? mean_ms(base.nodes[i]) : -1);
    }
    return o;
}

std::string bench_json(const FrameBench& b, const PeakGflops& peak, int threads, Precision precision, int frames,
                       const ParallelTrackersFigures& side) {
    // %.6g: the figures as they have always been written (an ostream's default precision).
    auto num = [](double v) { return json_number(v, 6); };
    const FrameTimings& ex = b.exit_aware;
    const Percentiles pe = percentiles(ex.frame_ms);
    std::string j = "{\n";
    auto field = [&](const char* key, const std::string& value) {
        j += std::string(j.size() > 2 ? ",\n" : "") + "  " + json_string(key) + ": " + value;
    };
    field("frame_ms_p50", num(pe.p50));
    field("frame_ms_p90", num(pe.p90));
    field("frame_ms_p99", num(pe.p99));
    field("frame_no_ood_ms_p50", num(percentiles(b.no_exit_ms).p50));
    field("frame_no_odin_ms_p50", num(percentiles(b.no_odin.frame_ms).p50));
    field("template_ms_p50", num(percentiles(ex.template_ms).p50));
    field("ood_head_ms_p50", num(percentiles(ex.ood_ms).p50));
    field("odin_step_ms_p50", num(percentiles(ex.odin_ms).p50));
    field("peak_gflops", num(peak.used));
    field("peak_gflops_avx512", num(peak.avx512));
    field("peak_gflops_avx2", num(peak.avx2));
    field("peak_gflops_bf16", num(peak.bf16));
    field("peak_gops_int8_avx512", num(peak.int8_avx512));
    field("peak_gops_int8_avxvnni", num(peak.int8_avxvnni));
    field("peak_gops_int8_avx2", num(peak.int8_avx2));
    field("frame_gmac", num(b.exit_macs / 1e9));
    field("frame_gflops", num(frame_gflops(b)));
    field("threads", std::to_string(threads));
    field("precision", json_string(precision_name(precision)));
    field("isa", json_string(isa_name(active_isa_level())));
    field("frames", std::to_string(frames));
    field("parallel_trackers", to_json(side));
    field("baseline", json_string(b.baseline_note));
    field("baseline_frame_ms_p50", b.have_baseline ? num(percentiles(b.baseline.frame_ms).p50) : "null");
    const std::map<std::string, BlockRow> blocks = group(ex.nodes, block_key),
                                          base_blocks = group(b.baseline.nodes, block_key);
    j += ",\n  \"blocks\": [";
    bool first = true;
    for (const char* n : kBlockOrder) {
        auto it = blocks.find(n);
        if (it == blocks.end()) continue;
        const double base_ms = base_of(b, base_blocks, n);
        j += std::string(first ? "\n" : ",\n") + "    {\"block\": " + json_string(n) +
             ", \"ms\": " + num(it->second.ms) + ", \"gmac\": " + num(it->second.macs / 1e9) +
             ", \"baseline_ms\": " + (base_ms > 0 ? num(base_ms) : "null") + "}";
        first = false;
    }
    return j + "\n  ]\n}\n";
}

}  // namespace exot
