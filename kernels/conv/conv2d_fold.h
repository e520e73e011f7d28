// A prepared convolution's weights as one [K, cout] matrix and one bias with its frozen batch
// norm and bias row folded in: what a reduced-precision copy (bf16, int8) is made from, so the
// batch norm is folded before the weights are rounded or quantised.
#pragma once

#include <cstdint>
#include <vector>

#include "kernels/conv/conv2d.h"

namespace exot {

struct FoldedConvWeights {
    int64_t K = 0;
    std::vector<float> b;      // [K, cout]
    std::vector<float> bias;   // [cout], or empty when there is none
};
FoldedConvWeights fold_conv_weights(const Conv2dLayer& c);

// Installs a reduced-precision matrix made from fold_conv_weights: the batch norm and bias row
// are gone from c, and the parity-order K blocks with them (cblock stays: it is the K order of
// the weights and of the rows).
void set_folded_weights(Conv2dLayer& c, PackedMatrix w, std::vector<float> bias);

}  // namespace exot
