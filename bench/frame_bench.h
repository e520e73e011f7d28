// The measurements of `exot bench`: the real tracker on real frames, after warm-up, timed per
// frame and per node of the search graph, in three runs on the same frames -- the exit-aware
// frame, the frame without the ODIN step, and the exit-aware frame again with every GEMM and
// convolution through OpenBLAS (bench/openblas_baseline.h) -- plus this machine's FMA peak,
// so every figure can be stated as a fraction of it and as a ratio to the baseline.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "engine/graph.h"
#include "tracker/core/tracking_loop.h"

namespace exot {

struct Percentiles {
    double p50 = 0, p90 = 0, p99 = 0;
};
// Nearest-rank percentiles; all 0 for no values.
Percentiles percentiles(std::vector<double> v);

// One tracker run over the frames, timed after 3 warm-up frames.
struct FrameTimings {
    std::vector<double> frame_ms;     // per timed frame, without its template update
    std::vector<double> ood_ms;       // the OOD head's forward
    std::vector<double> odin_ms;      // the ODIN step (input gradient, perturbation, re-run)
    std::vector<double> template_ms;  // template updates (only when timed)
    std::vector<NodeStats> nodes;     // the search graph's nodes over the timed frames
    double search_macs = 0;           // of the search graph, per frame (direct-convolution MACs)
    double search_executed_macs = 0;  // the products it computes (fewer where Winograd runs)
    double ood_executed_macs = 0;     // the same for the OOD head's forward
};

// Tracks `count` frames from frames[1..] (cycled), initialised on frames[0] at `init`; with
// `time_template` also times the template update on its own, max(5, count / 4) times.
// gemm_kernels: null for ours, else the set the network's GEMM and convolution nodes call
// (the OpenBLAS baseline's, bench/openblas_baseline.h). A progress line naming `label` goes to
// stderr when the run starts and then every 2 s.
FrameTimings time_frames(const std::shared_ptr<const ExotWeights>& weights, const std::vector<Image>& frames,
                         const Box& init, int count, bool odin, bool time_template,
                         const GemmKernelSet* gemm_kernels = nullptr, const char* label = "frames");

// GFLOP/s of the register-only loops (bench/fma_peak.h) on `threads` threads, and the one the
// figures are taken against: the active ISA's FMA peak, vdpbf16ps's with bf16, or with int8 the
// int8 instruction's of the int8 kernel level (GOP/s).
struct PeakGflops {
    double avx512 = 0, avx2 = 0, bf16 = 0, used = 0;
    double int8_avx512 = 0, int8_avxvnni = 0, int8_avx2 = 0;   // GOP/s, 0 where the CPU lacks it
};
PeakGflops measure_peak_gflops(int threads, Precision precision);

struct FrameBenchSettings {
    std::string weights_path;
    Precision precision = Precision::FP32;
    int threads = 1;
    int count = 40;         // timed frames per run
    bool baseline = true;   // run the OpenBLAS baseline when this build has it
    bool twin = true;       // also time the exit-aware frame with the other convolution algorithm
    bool contend = false;   // also time it with one core kept busy by a spinning thread
};

// The precision with the same number format and the other 3x3 convolution algorithm
// (fp32 <-> fp32-fast, bf16 <-> bf16-fast): Winograd against direct in one run. For int8, fp32
// (direct): the int8 frame against fp32 on the same ISA level in one run.
Precision winograd_twin(Precision p);

struct FrameBench {
    FrameTimings exit_aware, no_odin, baseline;
    std::vector<double> no_exit_ms;  // frames without the ODIN step minus their OOD head forward
    bool have_baseline = false;      // the baseline ran and its nodes match ours one to one
    std::string baseline_note;       // what the baseline was, or why it did not run
    double ood_macs = 0;             // the OOD head's forward
    double template_macs = 0;        // the template graph
    double exit_macs = 0;            // the exit-aware frame: search graph, head, ODIN step
    double exit_executed_macs = 0;   // the same counting the products actually computed

    // The exit-aware frame with the twin precision (settings.twin), and its executed products.
    Precision precision = Precision::FP32, twin_precision = Precision::FP32;
    FrameTimings twin;
    double twin_executed_macs = 0;

    // settings.contend: the exit-aware frame in alternating rounds, quiet and while a busy loop
    // holds one core (only frame_ms of `contended` is filled).
    std::vector<double> contend_quiet_ms;
    FrameTimings contended;
    std::string contend_note;        // what the busy loop was
    std::string ood_variant;         // "head input X, head Y" of the weights file ("" without a head)
    std::string ood_waits_for;       // what must have run before the OOD head can start
};

// The three runs. The baseline is fp32 sgemm: it runs on fp32 weights whatever the precision.
FrameBench run_frame_bench(const FrameBenchSettings& settings, const std::vector<Image>& frames, const Box& init);

}  // namespace exot
