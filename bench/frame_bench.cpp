#include "bench/frame_bench.h"

#include <algorithm>

#include "bench/fma_peak.h"
#include "bench/openblas_baseline.h"
#include "engine/cpu_features.h"
#include "kernels/gemm/gemm_int8.h"

namespace exot {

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

FrameTimings time_frames(const std::shared_ptr<const ExotWeights>& weights, const std::vector<Image>& frames,
                         const Box& init, int count, bool odin, bool time_template,
                         const GemmKernelSet* gemm_kernels) {
    FrameTimings t;
    TrackerOptions opt;
    opt.odin = odin;
    opt.gemm_kernels = gemm_kernels;
    TrackingLoop tracker(weights, opt);
    tracker.initialize(frames[0], init);
    const int warm = 3;
    for (int i = 0; i < warm + count; ++i) {
        if (i == warm) tracker.network().search_graph().reset_stats();
        const Image& img = frames[1 + static_cast<size_t>(i) % (frames.size() > 1 ? frames.size() - 1 : 1)];
        const FrameResult r = tracker.track(img);
        if (i < warm) continue;
        t.frame_ms.push_back(r.ms - r.template_ms);
        t.ood_ms.push_back(r.ood_ms);
        t.odin_ms.push_back(r.odin_ms);
        if (time_template && r.template_updated) t.template_ms.push_back(r.template_ms);
    }
    t.nodes = tracker.network().search_graph().stats();
    // The template update on its own, several times (the loop above updates only every N frames).
    if (time_template)
        for (int i = 0; i < std::max(5, count / 4); ++i) {
            const FrameResult r = tracker.track_from(frames[1 % frames.size()], tracker.state(), true);
            t.template_ms.push_back(r.template_ms);
        }
    t.search_macs = tracker.network().search_graph().total_macs();
    return t;
}

PeakGflops measure_peak_gflops(int threads, Precision precision) {
    PeakGflops p;
    p.avx512 = measure_fma_peak_gflops(Isa::Avx512, threads);
    p.avx2 = measure_fma_peak_gflops(Isa::Avx2, threads);
    p.bf16 = measure_bf16_dot_peak_gflops(threads);
    p.int8_avx512 = measure_int8_peak_gops(Isa::Avx512, threads);
    p.int8_avxvnni = measure_int8_peak_gops(Isa::AvxVnni, threads);
    p.int8_avx2 = measure_int8_peak_gops(Isa::Avx2, threads);
    const Isa q = int8_kernel_level();
    const double int8_peak = q == Isa::Avx512 ? p.int8_avx512 : q == Isa::AvxVnni ? p.int8_avxvnni
                           : q == Isa::Avx2 ? p.int8_avx2 : measure_fma_peak_gflops(Isa::Scalar, threads);
    // With bf16 the fraction of peak is taken against vdpbf16ps (about twice the fp32 FMA rate),
    // with int8 against its kernel level's int8 instruction (vpdpbusd: four times the FMA's).
    p.used = precision == Precision::BF16   ? p.bf16
             : precision == Precision::INT8 ? int8_peak
             : active_isa() == Isa::Avx512 ? p.avx512
             : active_isa() == Isa::Avx2   ? p.avx2
                                           : measure_fma_peak_gflops(Isa::Scalar, threads);
    return p;
}

FrameBench run_frame_bench(const FrameBenchSettings& s, const std::vector<Image>& frames, const Box& init) {
    FrameBench b;
    auto weights = ExotWeights::load(s.weights_path, s.precision);
    b.exit_aware = time_frames(weights, frames, init, s.count, true, true);
    b.no_odin = time_frames(weights, frames, init, s.count, false, false);

    // The same exit-aware frames through the baseline path.
    if (!s.baseline) {
        b.baseline_note = "not run (--no-baseline)";
    } else if (!openblas_baseline_available()) {
        b.baseline_note = "unavailable (this build has no OpenBLAS)";
    } else {
        if (s.precision != Precision::FP32) weights = ExotWeights::load(s.weights_path);
        ScopedOpenBlasBaseline baseline(s.threads);
        b.baseline_note = baseline.description();
        b.baseline = time_frames(weights, frames, init, s.count, true, true, &baseline.kernels());
    }
    b.have_baseline = !b.baseline.frame_ms.empty() && b.baseline.nodes.size() == b.exit_aware.nodes.size();
    for (size_t i = 0; i < b.no_odin.frame_ms.size(); ++i)
        b.no_exit_ms.push_back(b.no_odin.frame_ms[i] - b.no_odin.ood_ms[i]);

    ExotNetwork probe(weights);  // MAC counts of the OOD head and the template graph
    b.ood_macs = probe.ood_head() ? probe.ood_head()->graph().total_macs() : 0;
    b.template_macs = probe.template_graph().total_macs();
    // The ODIN step: the input gradient (about one head forward) plus the head's re-run.
    b.exit_macs = b.exit_aware.search_macs + 3 * b.ood_macs;
    return b;
}

}  // namespace exot
