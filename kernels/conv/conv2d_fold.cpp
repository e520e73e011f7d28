#include "kernels/conv/conv2d_fold.h"

#include "kernels/gemm/gemm_bf16.h"

namespace exot {

FoldedConvWeights fold_conv_weights(const Conv2dLayer& c) {
    const int64_t N = c.s.cout;
    FoldedConvWeights f;
    std::vector<float> b = unpack_kn(c.w);   // [K, cout], row 0 the bias when bias_row
    f.K = c.w.k();
    f.bias = c.bias;
    if (c.bias_row) {
        f.bias.assign(b.begin(), b.begin() + N);
        b.erase(b.begin(), b.begin() + N);
        f.K -= 1;
    }
    if (!c.bn_scale.empty()) {
        // (conv + bias) * scale + shift = conv with W * scale, + (bias * scale + shift).
        for (int64_t k = 0; k < f.K; ++k)
            for (int64_t n = 0; n < N; ++n) b[static_cast<size_t>(k * N + n)] *= c.bn_scale[static_cast<size_t>(n)];
        if (f.bias.empty()) f.bias.assign(static_cast<size_t>(N), 0.f);
        for (int64_t n = 0; n < N; ++n)
            f.bias[static_cast<size_t>(n)] = f.bias[static_cast<size_t>(n)] * c.bn_scale[static_cast<size_t>(n)] +
                                             c.bn_shift[static_cast<size_t>(n)];
    }
    f.b = std::move(b);
    return f;
}

void set_folded_weights(Conv2dLayer& c, PackedMatrix w, std::vector<float> bias) {
    c.w = std::move(w);
    c.bias = std::move(bias);
    c.bn_scale.clear();
    c.bn_shift.clear();
    c.bias_row = false;
    c.onednn_blocks = false;
}

}  // namespace exot
