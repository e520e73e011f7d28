#include "bench/bench_report.h"

#include <algorithm>
#include <cmath>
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
    if (s.kind == "conv" || s.kind == "winograd conv" || s.kind == "gemm" || s.kind == "attention") return s.kind;
    return "other";
}

bool is_product_node(const NodeStats& s) { return s.kind == "conv" || s.kind == "winograd conv" || s.kind == "gemm"; }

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

// The same frame counted with the products it executed (Winograd: fewer than direct MACs).
double frame_executed_gflops(const FrameBench& b) {
    const Percentiles pe = percentiles(b.exit_aware.frame_ms);
    return pe.p50 > 0 ? 2.0 * b.exit_executed_macs / (pe.p50 * 1e6) : 0;
}

double gflops_of(double macs, double ms) { return ms > 0 ? 2.0 * macs / (ms * 1e6) : 0; }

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
    if (!b.ood_variant.empty())
        appendf(o, "OOD variant: %s; head forward %.2f MMAC; the head needs %s. This engine runs the head after "
                   "the whole search graph for every variant (the two cores split each node), so the input changes "
                   "the head's cost, not the frame's ordering\n",
                b.ood_variant.c_str(), b.ood_macs / 1e6, b.ood_waits_for.c_str());
    const double gflops = frame_gflops(b);
    appendf(o,
            "exit-aware frame: %.2f GMAC, %.1f GFLOP/s = %.1f%% of peak; ODIN overhead %.1f%% of the frame "
            "without it; jitter p99/p50 %.2f\n",
            b.exit_macs / 1e9, gflops, peak > 0 ? 100 * gflops / peak : 0,
            pn.p50 > 0 ? 100.0 * (pe.p50 - pn.p50) / pn.p50 : 0, pe.p50 > 0 ? pe.p99 / pe.p50 : 0);

    if (b.exit_executed_macs < b.exit_macs * 0.999)
        appendf(o, "  counted with the products executed (Winograd): %.2f GMAC, %.1f GFLOP/s = %.1f%% of peak\n",
                b.exit_executed_macs / 1e9, frame_executed_gflops(b),
                peak > 0 ? 100 * frame_executed_gflops(b) / peak : 0);

    if (!b.twin.frame_ms.empty() && b.precision == Precision::INT8) {
        const Percentiles pw = percentiles(b.twin.frame_ms);
        appendf(o,
                "\nint8 against fp32 (same run, same ISA level, exit-aware frame p50):\n"
                "  %-10s %8.2f ms\n  %-10s %8.2f ms  %.2fx the fp32 frame's speed\n",
                precision_name(b.twin_precision), pw.p50, precision_name(b.precision), pe.p50,
                pe.p50 > 0 ? pw.p50 / pe.p50 : 0);
    } else if (!b.twin.frame_ms.empty()) {
        const Percentiles pw = percentiles(b.twin.frame_ms);
        const bool twin_is_winograd = precision_winograd_tile(b.twin_precision) > 0;
        const double wino_ms = twin_is_winograd ? pw.p50 : pe.p50, direct_ms = twin_is_winograd ? pe.p50 : pw.p50;
        const double wino_exec = twin_is_winograd ? b.twin_executed_macs : b.exit_executed_macs;
        appendf(o,
                "\nWinograd against direct 3x3 convolutions (same run, exit-aware frame p50):\n"
                "  %-10s (direct)   %8.2f ms  %6.1f%% of peak\n"
                "  %-10s (Winograd) %8.2f ms  %6.1f%% of peak counted with direct MACs, %.1f%% with the %.2f GMAC "
                "executed; %.2fx the direct frame's speed\n",
                precision_name(twin_is_winograd ? b.precision : b.twin_precision), direct_ms,
                peak > 0 ? 100 * gflops_of(b.exit_macs, direct_ms) / peak : 0,
                precision_name(twin_is_winograd ? b.twin_precision : b.precision), wino_ms,
                peak > 0 ? 100 * gflops_of(b.exit_macs, wino_ms) / peak : 0,
                peak > 0 ? 100 * gflops_of(wino_exec, wino_ms) / peak : 0, wino_exec / 1e9,
                wino_ms > 0 ? direct_ms / wino_ms : 0);
    }
    if (!b.contended.frame_ms.empty()) {
        const Percentiles pc = percentiles(b.contended.frame_ms), pq = percentiles(b.contend_quiet_ms);
        appendf(o,
                "\none core busy (%s; quiet and busy rounds alternating): exit-aware frame p50 %.2f ms (p90 %.2f) "
                "against %.2f ms quiet: %.2fx (ideal with 1.5 free cores of 2: 1.33x)\n",
                b.contend_note.c_str(), pc.p50, pc.p90, pq.p50, pq.p50 > 0 ? pc.p50 / pq.p50 : 0);
    }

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
            if (!is_product_node(nodes[i])) continue;
            ++total;
            faster += mean_ms(nodes[i]) < mean_ms(base.nodes[i]);
        }
        appendf(o, "ours faster than the baseline on %d of %d conv/GEMM nodes\n", faster, total);
    }
    if (per_node) {
        o += "\nconv and GEMM nodes (search graph, mean per frame)\n";
        for (size_t i = 0; i < nodes.size(); ++i)
            if (is_product_node(nodes[i]))
                row(o, nodes[i].name, mean_ms(nodes[i]), nodes[i].macs, peak,
                    have_base ? mean_ms(base.nodes[i]) : -1);
    }
    return o;
}

BenchChecks check_bench(const FrameBench& b, double before, double after) {
    BenchChecks c;
    char buf[512];
    if (before > 0 && after > 0 && std::fabs(after - before) > 0.1 * std::max(before, after)) {
        std::snprintf(buf, sizeof buf,
                      "the FMA peak measured %.1f GFLOP/s before the frames and %.1f after (%+.0f%%): the machine's "
                      "speed changed during the run (other load), so fractions of peak are uncertain",
                      before, after, 100.0 * (after - before) / before);
        c.warnings.push_back(buf);
    }
    const double lower = before > 0 && after > 0 ? std::min(before, after) : std::max(before, after);
    const double executed = frame_executed_gflops(b), direct = frame_gflops(b);
    if (lower > 0 && executed > lower) {
        std::snprintf(buf, sizeof buf,
                      "the frame ran at %.1f%% of the lower peak (%.1f GFLOP/s) counting the products it executed: "
                      "more than the machine can do, so the peak loop was slowed by other load and the fractions "
                      "of peak are too high",
                      100 * executed / lower, lower);
        c.warnings.push_back(buf);
    } else if (lower > 0 && direct > lower) {
        std::snprintf(buf, sizeof buf,
                      "the frame is at %.1f%% of peak counted with direct-convolution MACs only because Winograd "
                      "computes fewer products: %.1f%% counted with the products executed",
                      100 * direct / lower, 100 * executed / lower);
        c.notes.push_back(buf);
    }
    return c;
}

std::string bench_json(const FrameBench& b, const PeakGflops& peak, int threads, Precision precision, int frames,
                       const ParallelTrackersFigures& side, double peak_after, const BenchChecks& checks) {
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
    field("ood_variant", b.ood_variant.empty() ? "null" : json_string(b.ood_variant));
    field("ood_head_gmac", num(b.ood_macs / 1e9));
    field("peak_gflops", num(peak.used));
    field("peak_gflops_avx512", num(peak.avx512));
    field("peak_gflops_avx2", num(peak.avx2));
    field("peak_gflops_bf16", num(peak.bf16));
    field("peak_gops_int8_avx512", num(peak.int8_avx512));
    field("peak_gops_int8_avxvnni", num(peak.int8_avxvnni));
    field("peak_gops_int8_avx2", num(peak.int8_avx2));
    field("frame_gmac", num(b.exit_macs / 1e9));
    field("frame_gflops", num(frame_gflops(b)));
    field("frame_executed_gmac", num(b.exit_executed_macs / 1e9));
    field("frame_executed_gflops", num(frame_executed_gflops(b)));
    field("peak_gflops_after", peak_after > 0 ? num(peak_after) : "null");
    if (!b.twin.frame_ms.empty()) {
        field("twin_precision", json_string(precision_name(b.twin_precision)));
        field("twin_frame_ms_p50", num(percentiles(b.twin.frame_ms).p50));
        field("twin_frame_executed_gmac", num(b.twin_executed_macs / 1e9));
    } else {
        field("twin_precision", "null");
        field("twin_frame_ms_p50", "null");
        field("twin_frame_executed_gmac", "null");
    }
    if (!b.contended.frame_ms.empty()) {
        const double q = percentiles(b.contend_quiet_ms).p50, c = percentiles(b.contended.frame_ms).p50;
        field("contend_quiet_frame_ms_p50", num(q));
        field("contended_frame_ms_p50", num(c));
        field("contended_ratio", num(q > 0 ? c / q : 0));
        field("contend", json_string(b.contend_note));
    } else {
        field("contend_quiet_frame_ms_p50", "null");
        field("contended_frame_ms_p50", "null");
        field("contended_ratio", "null");
        field("contend", "null");
    }
    auto list = [&](const std::vector<std::string>& v) {
        std::string s = "[";
        for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + json_string(v[i]);
        return s + "]";
    };
    field("warnings", list(checks.warnings));
    field("notes", list(checks.notes));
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
