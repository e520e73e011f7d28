#include "bench/frame_bench.h"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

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
                         const GemmKernelSet* gemm_kernels, const char* label) {
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    auto last = start;
    std::fprintf(stderr, "exot bench: %s: %d warm-up + %d timed frames\n", label, 3, count);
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
        const auto now = clock::now();
        if (now - last >= std::chrono::seconds(2)) {
            last = now;
            std::fprintf(stderr, "exot bench: %s: frame %d of %d (%.0f s)\n", label, i + 1, warm + count,
                         std::chrono::duration<double>(now - start).count());
        }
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
    t.search_executed_macs = tracker.network().search_graph().total_executed_macs();
    if (OodHead* h = tracker.network().ood_head()) t.ood_executed_macs = h->graph().total_executed_macs();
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
    p.used = precision_is_bf16(precision)   ? p.bf16
             : precision == Precision::INT8 ? int8_peak
             : active_isa() == Isa::Avx512 ? p.avx512
             : active_isa() == Isa::Avx2   ? p.avx2
                                           : measure_fma_peak_gflops(Isa::Scalar, threads);
    return p;
}

Precision winograd_twin(Precision p) {
    switch (p) {
        case Precision::FP32: return Precision::FP32_FAST;
        case Precision::FP32_FAST: return Precision::FP32;
        case Precision::BF16: return Precision::BF16_FAST;
        case Precision::BF16_FAST: return Precision::BF16;
        case Precision::INT8: return Precision::FP32;   // int8 against fp32 on the same level
    }
    return p;
}

namespace {

// A thread spinning on one core (the last one this process may use, when it can be pinned)
// while it lives: the camera driver or control loop a robot PC runs beside the tracker.
class BusyCore {
public:
    BusyCore() {
        thread_ = std::thread([this] {
            volatile uint64_t n = 0;
            while (!stop_.load(std::memory_order_relaxed)) n = n + 1;
        });
        cpu_set_t allowed;
        CPU_ZERO(&allowed);
        int cpu = -1;
        if (sched_getaffinity(0, sizeof allowed, &allowed) == 0)
            for (int c = 0; c < CPU_SETSIZE; ++c)
                if (CPU_ISSET(c, &allowed)) cpu = c;
        if (cpu >= 0) {
            cpu_set_t one;
            CPU_ZERO(&one);
            CPU_SET(cpu, &one);
            if (pthread_setaffinity_np(thread_.native_handle(), sizeof one, &one) == 0) cpu_ = cpu;
        }
    }
    ~BusyCore() {
        stop_.store(true);
        thread_.join();
    }
    std::string description() const {
        return cpu_ >= 0 ? "one spinning thread pinned to CPU " + std::to_string(cpu_)
                         : std::string("one spinning thread (not pinned: the affinity call failed)");
    }

private:
    std::atomic<bool> stop_{false};
    std::thread thread_;
    int cpu_ = -1;
};

}  // namespace

FrameBench run_frame_bench(const FrameBenchSettings& s, const std::vector<Image>& frames, const Box& init) {
    FrameBench b;
    b.precision = s.precision;
    b.twin_precision = winograd_twin(s.precision);
    auto weights = ExotWeights::load(s.weights_path, s.precision);
    b.exit_aware = time_frames(weights, frames, init, s.count, true, true, nullptr, "exit-aware frames");
    if (s.contend) {
        // Quiet and busy rounds alternate, so a change in the machine's other load during the
        // run weighs on both figures alike.
        constexpr int kRounds = 4;
        const int per_round = std::max(1, s.count / kRounds);
        for (int r = 0; r < kRounds; ++r) {
            const FrameTimings q = time_frames(weights, frames, init, per_round, true, false, nullptr,
                                               "exit-aware frames, quiet round");
            b.contend_quiet_ms.insert(b.contend_quiet_ms.end(), q.frame_ms.begin(), q.frame_ms.end());
            const BusyCore busy;
            b.contend_note = busy.description();
            const FrameTimings c = time_frames(weights, frames, init, per_round, true, false, nullptr,
                                               "exit-aware frames, one core busy");
            b.contended.frame_ms.insert(b.contended.frame_ms.end(), c.frame_ms.begin(), c.frame_ms.end());
        }
    }
    b.no_odin = time_frames(weights, frames, init, s.count, false, false, nullptr, "frames without the ODIN step");
    if (s.twin) {
        const std::string label = std::string("exit-aware frames, ") + precision_name(b.twin_precision);
        const auto twin = ExotWeights::load(s.weights_path, b.twin_precision);
        b.twin = time_frames(twin, frames, init, s.count, true, false, nullptr, label.c_str());
        b.twin_executed_macs = b.twin.search_executed_macs + 2 * b.twin.ood_executed_macs;
    }

    // The same exit-aware frames through the baseline path.
    if (!s.baseline) {
        b.baseline_note = "not run (--no-baseline)";
    } else if (!openblas_baseline_available()) {
        b.baseline_note = "unavailable (this build has no OpenBLAS)";
    } else {
        if (s.precision != Precision::FP32) weights = ExotWeights::load(s.weights_path);
        ScopedOpenBlasBaseline baseline(s.threads);
        b.baseline_note = baseline.description();
        b.baseline = time_frames(weights, frames, init, s.count, true, true, &baseline.kernels(),
                                 "exit-aware frames, OpenBLAS baseline");
    }
    b.have_baseline = !b.baseline.frame_ms.empty() && b.baseline.nodes.size() == b.exit_aware.nodes.size();
    for (size_t i = 0; i < b.no_odin.frame_ms.size(); ++i)
        b.no_exit_ms.push_back(b.no_odin.frame_ms[i] - b.no_odin.ood_ms[i]);

    ExotNetwork probe(weights);  // MAC counts of the OOD head and the template graph
    b.ood_macs = probe.ood_head() ? probe.ood_head()->graph().total_macs() : 0;
    b.template_macs = probe.template_graph().total_macs();
    // The ODIN step: the input gradient (about one head forward) plus the head's re-run.
    b.exit_macs = b.exit_aware.search_macs + 3 * b.ood_macs;
    // Executed: the head's forward twice (Winograd where selected), its input gradient direct.
    b.exit_executed_macs = b.exit_aware.search_executed_macs + 2 * b.exit_aware.ood_executed_macs + b.ood_macs;
    if (s.twin) b.twin_executed_macs += b.ood_macs;
    const ExotConfig& c = weights->cfg;
    if (c.ood_head) {
        b.ood_variant = std::string("head input ") + ood_head_input_name(c.ood_input) + ", head " +
                        ood_head_type_name(c.ood_type);
        switch (c.ood_input) {
            case OodHeadInput::Backbone:
                b.ood_waits_for = "the search backbone + bottleneck only (could overlap the transformer)";
                break;
            case OodHeadInput::EncFeat:
                b.ood_waits_for = "the encoder (its search tokens): head + ODIN step follow it on the critical path";
                break;
            case OodHeadInput::SimFeat:
                b.ood_waits_for = "the encoder and decoder (enc . hs similarity): head + ODIN step follow them on the "
                                  "critical path";
                break;
            case OodHeadInput::Hs:
                b.ood_waits_for = "the decoder (hs): the MLP-only head and its ODIN step follow it on the critical path";
                break;
        }
    }
    return b;
}

}  // namespace exot
