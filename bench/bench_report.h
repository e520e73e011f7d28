// What `exot bench` reports of its measurements (bench/frame_bench.h): the latency table, the
// per-block, per-node-class and (optionally) per-node tables with GFLOP/s as a fraction of the
// peak and the ratio to the OpenBLAS baseline, and the same figures as a JSON file.
#pragma once

#include <string>

#include "bench/frame_bench.h"
#include "bench/parallel_trackers.h"

namespace exot {

// The block a search-graph node belongs to, from its name ("search.layer2.3.conv1" ->
// "backbone layer2"); "other" for the rest.
std::string block_of(const std::string& node);

// The tables, as printed after the peak line. `per_node` adds every conv and GEMM node.
std::string format_bench_report(const FrameBench& b, double peak_gflops, bool per_node);

// {"frame_ms_p50": ..., ..., "blocks": [{"block", "ms", "gmac", "baseline_ms"}, ...]}; a
// missing baseline figure is null.
// side: the Trackers-side-by-side figures (`parallel_trackers`, null when not measured).
std::string bench_json(const FrameBench& b, const PeakGflops& peak, int threads, Precision precision, int frames,
                       const ParallelTrackersFigures& side);

}  // namespace exot
