// The frame's intermediate tensors in the reference fixtures' layout (NCHW for feature maps,
// (tokens, 1, channels) for sequences), for `exot track --dump` and the parity tests.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace exot {

class ExotNetwork;
struct OdinStepView;

struct DumpTensor {
    std::string name;
    std::vector<int64_t> shape;
    std::vector<float> data;
};

// Needs a network built with keep_intermediates, after run_search() (and the OOD head). With
// `odin` (the tracker's odin_step() of the same frame, when it ran) the ODIN step's tensors too.
std::vector<DumpTensor> collect_dump(ExotNetwork& net, const OdinStepView* odin = nullptr);
// Writes DIR/tensors.tsv and DIR/tensors/NAME.bin (raw little-endian float32).
void write_dump(const std::string& dir, const std::vector<DumpTensor>& tensors);

}  // namespace exot
