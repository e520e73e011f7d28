#include "kernels/conv/conv2d_int8.h"

#include <stdexcept>

#include "kernels/conv/conv2d_fold.h"
#include "kernels/gemm/gemm_int8.h"

namespace exot {

void convert_to_int8(Conv2dLayer& c) {
    if (c.w.int8()) return;
    if (c.w.bf16()) throw std::invalid_argument("convert_to_int8: the convolution is bf16");
    FoldedConvWeights f = fold_conv_weights(c);
    set_folded_weights(c, pack_weights_kn_int8(f.b.data(), f.K, c.s.cout, c.s.cout), std::move(f.bias));
}

}  // namespace exot
