// The tensors an EXOT-ST model of a given config must have (names and shapes as in the
// upstream state_dict), and the check of a weights file against them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tracker/model/model_config.h"

namespace exot {

class WeightsFile;

struct ParamSpec {
    std::string name;
    std::vector<int64_t> shape;  // empty = scalar
    bool is_int = false;         // num_batches_tracked
};

std::vector<ParamSpec> expected_params(const ExotConfig& c);
// "obj_cls." for the cls head (upstream's CLS_MLP), "odin_cls." for every other OOD head.
std::string ood_param_prefix(const ExotConfig& c);

// Throws WeightsError naming the file and the first mismatches: missing tensors, wrong
// shapes or dtypes. Extra tensors are reported too (a different architecture). An hs head
// whose file carries the reduce convolutions is refused with the reason.
void check_params(const WeightsFile& f, const ExotConfig& c);

struct ParamCount {
    int64_t state_values = 0;   // every value in the file
    int64_t parameters = 0;     // learnable parameters (nn.Parameter): no BN statistics, no frozen BN
    int64_t bytes = 0;
};
ParamCount count_params(const WeightsFile& f);

}  // namespace exot
