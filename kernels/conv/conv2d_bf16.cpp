#include "kernels/conv/conv2d_bf16.h"

#include "kernels/conv/winograd.h"
#include "kernels/gemm/gemm_bf16.h"

namespace exot {

void convert_to_bf16(Conv2dLayer& c) {
    if (c.winograd) convert_to_bf16(*c.winograd);
    if (c.w.bf16()) return;
    const int64_t N = c.s.cout;
    std::vector<float> b = unpack_kn(c.w);   // [K, cout], row 0 the bias when bias_row
    int64_t K = c.w.k();
    const float* w = b.data();
    std::vector<float> bias = c.bias;
    if (c.bias_row) {
        bias.assign(b.begin(), b.begin() + N);
        w += N;
        K -= 1;
    }
    if (!c.bn_scale.empty()) {
        // (conv + bias) * scale + shift = conv with W * scale, + (bias * scale + shift).
        std::vector<float> folded(w, w + K * N);
        for (int64_t k = 0; k < K; ++k)
            for (int64_t n = 0; n < N; ++n) folded[static_cast<size_t>(k * N + n)] *= c.bn_scale[static_cast<size_t>(n)];
        if (bias.empty()) bias.assign(static_cast<size_t>(N), 0.f);
        for (int64_t n = 0; n < N; ++n)
            bias[static_cast<size_t>(n)] = bias[static_cast<size_t>(n)] * c.bn_scale[static_cast<size_t>(n)] +
                                           c.bn_shift[static_cast<size_t>(n)];
        c.w = pack_weights_kn_bf16(folded.data(), K, N, N);
        c.bn_scale.clear();
        c.bn_shift.clear();
    } else {
        c.w = pack_weights_kn_bf16(w, K, N, N);
    }
    c.bias = std::move(bias);
    c.bias_row = false;
    c.onednn_blocks = false;   // cblock stays: it is the K order of the weights and of im2col
}

}  // namespace exot
