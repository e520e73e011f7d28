#include "kernels/conv/conv2d_bf16.h"

#include "kernels/conv/conv2d_fold.h"
#include "kernels/conv/winograd.h"
#include "kernels/gemm/gemm_bf16.h"

namespace exot {

void convert_to_bf16(Conv2dLayer& c) {
    if (c.winograd) convert_to_bf16(*c.winograd);
    if (c.w.bf16()) return;
    FoldedConvWeights f = fold_conv_weights(c);
    set_folded_weights(c, pack_weights_kn_bf16(f.b.data(), f.K, c.s.cout, c.s.cout), std::move(f.bias));
}

}  // namespace exot
