#include "kernels/conv/conv2d_int8.h"

#include <algorithm>
#include <stdexcept>
#include <vector>

#include "kernels/conv/conv2d_fold.h"
#include "kernels/gemm/gemm_int8.h"

namespace exot {

bool int8_tap_path(const Conv2dShape& s) { return (s.kh > 1 || s.kw > 1) && s.cin >= 16 && s.cin % 16 == 0; }

void convert_to_int8(Conv2dLayer& c) {
    if (c.w.int8()) return;
    if (c.w.bf16()) throw std::invalid_argument("convert_to_int8: the convolution is bf16");
    FoldedConvWeights f = fold_conv_weights(c);
    if (int8_tap_path(c.s) && c.cblock > 0 && c.cblock < c.s.cin) {
        // (ci / cblock, ky, kx, ci % cblock) to (ky, kx, ci): rows of the [K, cout] matrix moved.
        const int64_t N = c.s.cout, cb = c.cblock;
        std::vector<float> plain(f.b.size());
        for (int ky = 0; ky < c.s.kh; ++ky)
            for (int kx = 0; kx < c.s.kw; ++kx)
                for (int64_t ci = 0; ci < c.s.cin; ++ci) {
                    const int64_t from = (((ci / cb) * c.s.kh + ky) * c.s.kw + kx) * cb + ci % cb;
                    const int64_t to = (static_cast<int64_t>(ky) * c.s.kw + kx) * c.s.cin + ci;
                    std::copy(f.b.begin() + from * N, f.b.begin() + (from + 1) * N, plain.begin() + to * N);
                }
        f.b = std::move(plain);
        c.cblock = 0;
    }
    set_folded_weights(c, pack_weights_kn_int8(f.b.data(), f.K, c.s.cout, c.s.cout), std::move(f.bias));
}

}  // namespace exot
