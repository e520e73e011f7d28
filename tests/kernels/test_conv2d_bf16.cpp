// Convolutions switched to bf16 (kernels/conv/conv2d_bf16.h) against the direct reference convolution
// on the same rounded operands: the batch norm folded into the weights before rounding, a bias
// row moved to the fp32 bias, every path of conv2d_nhwc (1x1 direct, strided gather, implicit
// GEMM, kernel taps over a padded bf16 input, the 7x7 stem).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "tests/support/kernel_checks.h"
#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/conv/conv2d_bf16.h"
#include "kernels/gemm/gemm_bf16.h"

using namespace exot;

namespace {

using exot_test::random_vec;

struct Case {
    Conv2dShape s;
    int H, W;
    bool onednn_order, bias, bn, residual, relu;
};

}  // namespace

TEST_CASE("bf16 convolutions equal the reference on bf16-rounded input and folded weights") {
    set_num_threads(2);
    const std::vector<Case> cases = {
        {{3, 16, 7, 7, 2, 3}, 37, 35, true, false, true, false, true},      // the stem
        {{32, 40, 1, 1, 1, 0}, 9, 11, true, true, false, false, false},     // 1x1 with a bias row
        {{32, 48, 1, 1, 1, 0}, 9, 11, true, false, true, true, true},       // 1x1 + BN + residual
        {{24, 40, 1, 1, 2, 0}, 13, 9, true, false, true, false, false},     // strided 1x1 (downsample)
        {{32, 24, 3, 3, 1, 1}, 10, 12, true, false, true, false, true},     // 3x3, channel blocks
        {{32, 24, 3, 3, 2, 1}, 11, 12, true, false, true, false, true},     // 3x3 stride 2
        {{160, 40, 3, 3, 1, 1}, 6, 5, true, false, true, false, true},      // 128+ channels: taps (bf16 padded input)
        {{128, 40, 3, 3, 2, 1}, 17, 16, true, false, true, true, true},     // taps, stride 2, residual
        {{64, 32, 3, 3, 1, 1}, 9, 20, true, false, true, false, true},      // taps from 64 channels in bf16
        {{256, 24, 3, 3, 1, 1}, 4, 30, false, true, true, false, true},     // taps, folded order, whole-tap segments
        {{20, 33, 3, 3, 1, 1}, 7, 8, false, true, true, false, true},       // folded at make_conv2d
    };
    int idx = 0;
    for (const Case& c : cases) {
        const Conv2dShape& s = c.s;
        const uint32_t seed = uint32_t(100 + idx++);
        const std::vector<float> w = random_vec(size_t(s.cout) * s.cin * s.kh * s.kw, seed);
        const std::vector<float> in = random_vec(size_t(c.H) * c.W * s.cin, seed + 1, -2.f, 2.f);
        const std::vector<float> bias = random_vec(size_t(s.cout), seed + 2);
        const std::vector<float> scale = random_vec(size_t(s.cout), seed + 3, 0.5f, 1.5f);
        const std::vector<float> shift = random_vec(size_t(s.cout), seed + 4);
        const float* b = c.bias ? bias.data() : nullptr;
        const float* sc = c.bn ? scale.data() : nullptr;
        const float* sh = c.bn ? shift.data() : nullptr;
        Conv2dLayer layer = c.onednn_order ? make_conv2d_onednn_order(s, w.data(), b, sc, sh) : make_conv2d(s, w.data(), b, sc, sh);
        convert_to_bf16(layer);
        REQUIRE(layer.w.bf16() != nullptr);
        CHECK(layer.bn_scale.empty());
        CHECK_FALSE(layer.bias_row);

        const int Ho = conv_out_size(c.H, s.kh, s.stride, s.pad), Wo = conv_out_size(c.W, s.kw, s.stride, s.pad);
        const size_t out_n = size_t(Ho) * Wo * s.cout;
        const std::vector<float> res = random_vec(out_n, seed + 5);
        std::vector<float> scratch(std::max<size_t>(1, conv2d_scratch_floats(layer, c.H, c.W)));
        std::vector<float> out(out_n);
        conv2d_nhwc(layer, in.data(), c.H, c.W, out.data(), c.residual ? res.data() : nullptr, c.relu, scratch.data());

        // Reference: y = conv(round(x), round(w * scale)) + (bias * scale + shift), + residual, relu.
        const int64_t per_out = int64_t(s.cin) * s.kh * s.kw;
        std::vector<float> wr(w.size()), br(size_t(s.cout), 0.f), xr(in.size());
        for (int o = 0; o < s.cout; ++o) {
            const float f = sc ? sc[o] : 1.f;
            for (int64_t i = 0; i < per_out; ++i) wr[size_t(o * per_out + i)] = bf16_round(w[size_t(o * per_out + i)] * f);
            br[size_t(o)] = (b ? b[o] : 0.f) * f + (sh ? sh[o] : 0.f);
        }
        for (size_t i = 0; i < in.size(); ++i) xr[i] = bf16_round(in[i]);
        std::vector<float> ref(out_n);
        conv2d_reference_nhwc(s, wr.data(), br.data(), xr.data(), c.H, c.W, ref.data());
        double worst = 0, scale_ref = 1;
        for (size_t i = 0; i < out_n; ++i) {
            float r = ref[i] + (c.residual ? res[i] : 0.f);
            if (c.relu) r = std::max(r, 0.f);
            scale_ref = std::max(scale_ref, double(std::fabs(r)));
            worst = std::max(worst, std::isfinite(out[i]) ? std::fabs(double(out[i]) - r) : INFINITY);
        }
        const double tol = 2e-6 * std::sqrt(double(per_out)) * scale_ref;
        INFO("case " << idx - 1 << " cin " << s.cin << " cout " << s.cout << " k " << s.kh << " stride " << s.stride
                     << ": worst " << worst << ", tolerance " << tol);
        CHECK(worst <= tol);
    }
    set_num_threads(1);
}
