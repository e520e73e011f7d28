// The published layouts of the benchmarks `exot eval` runs on.
//
// TREK-150: sequence folders (frames in img/, groundtruth_rect.txt, -1,-1,-1,-1 = absent),
// optionally grouped one level deep (read_dataset in tracker/eval/dataset.h).
// RMOT-223: the same annotation convention, in two splits, `auto` and `human`: a root holding
// folders of those names is read as both splits; any other root (e.g. DIR/auto) as one. A
// split folder with a data_RGB/ sub-folder (upstream's layout) is read from there. A
// ground-truth file with one line fewer than the frames has no line for the first frame,
// which then gets the first line's box (upstream's UR5Dataset repeats it the same way).
#pragma once

#include <string>
#include <vector>

#include "tracker/eval/dataset.h"

namespace exot {

enum class Benchmark { Trek150, Rmot223 };

// "trek150" or "rmot" (also "trek-150", "rmot223", "rmot-223"; any case); std::invalid_argument otherwise.
Benchmark parse_benchmark(const std::string& name);
const char* benchmark_name(Benchmark b);

struct DatasetSplit {
    std::string name;  // "" without splits, else the split folder's name
    std::string root;  // the folder its sequences were read from (a valid --root for that split alone)
    std::vector<Sequence> sequences;
};

// Throws std::runtime_error for a missing root, a split without sequences, or a bad sequence.
std::vector<DatasetSplit> read_benchmark(Benchmark b, const std::string& root);

}  // namespace exot
