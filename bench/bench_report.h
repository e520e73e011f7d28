// What `exot bench` reports of its measurements (bench/frame_bench.h): the latency table, the
// per-block, per-node-class and (optionally) per-node tables with GFLOP/s as a fraction of the
// peak and the ratio to the OpenBLAS baseline, and the same figures as a JSON file.
#pragma once

#include <string>
#include <vector>

#include "bench/frame_bench.h"
#include "bench/parallel_trackers.h"

namespace exot {

// The block a search-graph node belongs to, from its name ("search.layer2.3.conv1" ->
// "backbone layer2"); "other" for the rest.
std::string block_of(const std::string& node);

// The tables, as printed after the peak line. `per_node` adds every conv and GEMM node.
std::string format_bench_report(const FrameBench& b, double peak_gflops, bool per_node);

// The honesty checks on one run, each a sentence: the peak measured before and after the
// frames differing by more than 10%, or a frame above 100% of the lower peak counted with the
// products it actually executed (a busy machine slowed the peak loop). A frame above 100%
// counted with direct-convolution MACs only because Winograd computes fewer products is not a
// warning; `notes` says so instead.
struct BenchChecks {
    std::vector<std::string> warnings, notes;
};
BenchChecks check_bench(const FrameBench& b, double peak_before, double peak_after);

// {"frame_ms_p50": ..., ..., "blocks": [{"block", "ms", "gmac", "baseline_ms"}, ...]}; a
// missing baseline figure is null.
// side: the Trackers-side-by-side figures (`parallel_trackers`, null when not measured).
// peak_after: the peak of the precision measured again after the frames; checks: check_bench's.
std::string bench_json(const FrameBench& b, const PeakGflops& peak, int threads, Precision precision, int frames,
                       const ParallelTrackersFigures& side, double peak_after = 0, const BenchChecks& checks = {});

}  // namespace exot
