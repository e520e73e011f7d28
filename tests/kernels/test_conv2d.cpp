#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/conv/conv2d.h"
#include "tests/support/kernel_checks.h"

using namespace exot;
using namespace exot_test;

namespace {

// Error bound relative to the reference's scale, growing like sqrt of the reduction length.
void expect_close(const std::vector<float>& got, const std::vector<float>& ref, int64_t reduction,
                  const std::string& what) {
    exot_test::check_close_to_scale(got, ref, reduction, what);
    CHECK(exot_test::all_finite(got));
}

struct ConvCase {
    int cin, cout, k, stride, pad, H, W;
    std::string str() const {
        return std::to_string(k) + "x" + std::to_string(k) + "/s" + std::to_string(stride) + "/p" +
               std::to_string(pad) + " " + std::to_string(cin) + "->" + std::to_string(cout) + " on " +
               std::to_string(H) + "x" + std::to_string(W);
    }
};

// The shapes the model uses (at small extents) plus odd ones around them.
const ConvCase kConvCases[] = {
    {3, 64, 7, 2, 3, 33, 29},   // stem (few channels: kernel-row segments of the tap path)
    {3, 5, 7, 2, 3, 13, 16},
    {5, 17, 3, 1, 1, 9, 11},    // 3x3 s1
    {64, 64, 3, 1, 1, 8, 7},
    {16, 33, 3, 2, 1, 10, 7},   // 3x3 s2
    {33, 20, 3, 2, 1, 5, 5},
    {512, 40, 3, 2, 1, 6, 5},   // 3x3 s2 over 512 channels
    {7, 19, 1, 1, 0, 5, 6},     // 1x1 s1 (direct GEMM)
    {256, 64, 1, 1, 0, 4, 3},
    {24, 40, 1, 2, 0, 9, 8},    // 1x1 s2 (gathered rows)
    {13, 9, 1, 2, 0, 7, 7},
    {1300, 8, 1, 2, 0, 5, 4},   // 1x1 s2 with K above the generated-rows limit: gathered into scratch
    {150, 70, 3, 1, 1, 6, 6},   // K = 1350: im2col into scratch
    {128, 40, 3, 1, 1, 7, 16},  // 3x3 over 128+ channels: read per tap from the padded input
    {256, 33, 3, 2, 1, 9, 30},  // taps, stride 2, 15-pixel rows
    {128, 20, 3, 1, 1, 3, 1},   // taps, one-pixel rows
    {144, 17, 3, 1, 0, 6, 31},  // taps without padding, segments of 16 channels
    {384, 19, 5, 1, 2, 5, 9},   // taps, 5x5, segments of 128 channels
    {6, 11, 3, 1, 0, 7, 9},     // no padding
    {4, 6, 1, 1, 1, 4, 5},      // 1x1 with padding: general path
    {5, 7, 5, 3, 2, 11, 10},    // other kernel/stride
    {2, 3, 3, 2, 1, 1, 1},      // 1x1 input
};

}  // namespace

TEST_CASE("conv_out_size") {
    CHECK(conv_out_size(320, 7, 2, 3) == 160);
    CHECK(conv_out_size(20, 3, 2, 1) == 10);
    CHECK(conv_out_size(10, 3, 1, 1) == 10);
    CHECK(conv_out_size(5, 1, 2, 0) == 3);
    CHECK_THROWS_AS(conv_out_size(2, 7, 1, 1), std::invalid_argument);
    CHECK_THROWS_AS(conv_out_size(4, 3, 0, 1), std::invalid_argument);
}

TEST_CASE("conv2d_nhwc matches the direct reference for every kernel, stride and pad") {
    IsaGuard guard;
    for (Isa isa : cpu_isas()) {
        REQUIRE(set_isa_limit(isa));
        for (int threads : {1, 2}) {
            set_num_threads(threads);
            for (const ConvCase& cc : kConvCases) {
                const Conv2dShape s{cc.cin, cc.cout, cc.k, cc.k, cc.stride, cc.pad};
                const int Ho = conv_out_size(cc.H, cc.k, cc.stride, cc.pad);
                const int Wo = conv_out_size(cc.W, cc.k, cc.stride, cc.pad);
                const auto w = random_vec(static_cast<size_t>(cc.cout * cc.cin * cc.k * cc.k), 1);
                const auto bias = random_vec(static_cast<size_t>(cc.cout), 2);
                const auto x = random_vec(static_cast<size_t>(cc.H * cc.W * cc.cin), 3);
                const auto res = random_vec(static_cast<size_t>(Ho * Wo * cc.cout), 4);
                const int64_t red = static_cast<int64_t>(cc.cin) * cc.k * cc.k;
                const std::string what = cc.str() + " " + isa_name(isa) + " threads=" + std::to_string(threads);

                std::vector<float> ref(static_cast<size_t>(Ho * Wo * cc.cout));
                conv2d_reference_nhwc(s, w.data(), bias.data(), x.data(), cc.H, cc.W, ref.data());

                const Conv2dLayer layer = make_conv2d(s, w.data(), bias.data(), nullptr, nullptr);
                std::vector<float> scratch(conv2d_scratch_floats(layer, cc.H, cc.W) + 1);
                if (cc.k == 1 && cc.stride == 1 && cc.pad == 0) CHECK(conv2d_scratch_floats(layer, cc.H, cc.W) == 0);
                std::vector<float> out(ref.size(), std::nanf(""));
                conv2d_nhwc(layer, x.data(), cc.H, cc.W, out.data(), nullptr, false, scratch.data());
                expect_close(out, ref, red, what + " bias");

                // Residual then relu.
                std::vector<float> ref2 = ref;
                for (size_t i = 0; i < ref2.size(); ++i) ref2[i] = std::max(0.f, ref2[i] + res[i]);
                conv2d_nhwc(layer, x.data(), cc.H, cc.W, out.data(), res.data(), true, scratch.data());
                expect_close(out, ref2, red, what + " residual+relu");

                // No bias at all.
                const Conv2dLayer nb = make_conv2d(s, w.data(), nullptr, nullptr, nullptr);
                CHECK(nb.bias.empty());
                std::vector<float> ref3(ref.size());
                conv2d_reference_nhwc(s, w.data(), nullptr, x.data(), cc.H, cc.W, ref3.data());
                conv2d_nhwc(nb, x.data(), cc.H, cc.W, out.data(), nullptr, false, scratch.data());
                expect_close(out, ref3, red, what + " no bias");
            }
        }
    }
}

TEST_CASE("folded batch norm equals scale/shift applied after the reference convolution") {
    IsaGuard guard;
    for (Isa isa : cpu_isas()) {
        REQUIRE(set_isa_limit(isa));
        set_num_threads(2);
        for (const ConvCase& cc : kConvCases) {
            const Conv2dShape s{cc.cin, cc.cout, cc.k, cc.k, cc.stride, cc.pad};
            const int Ho = conv_out_size(cc.H, cc.k, cc.stride, cc.pad);
            const int Wo = conv_out_size(cc.W, cc.k, cc.stride, cc.pad);
            const auto w = random_vec(static_cast<size_t>(cc.cout * cc.cin * cc.k * cc.k), 5);
            const auto bias = random_vec(static_cast<size_t>(cc.cout), 6);
            const auto scale = random_vec(static_cast<size_t>(cc.cout), 7, 0.2f, 3.f);
            const auto shift = random_vec(static_cast<size_t>(cc.cout), 8, -2.f, 2.f);
            const auto x = random_vec(static_cast<size_t>(cc.H * cc.W * cc.cin), 9);
            const int64_t red = static_cast<int64_t>(cc.cin) * cc.k * cc.k;
            for (bool with_bias : {false, true}) {
                std::vector<float> ref(static_cast<size_t>(Ho * Wo * cc.cout));
                conv2d_reference_nhwc(s, w.data(), with_bias ? bias.data() : nullptr, x.data(), cc.H, cc.W, ref.data());
                for (size_t i = 0; i < ref.size(); ++i) {
                    const size_t o = i % static_cast<size_t>(cc.cout);
                    ref[i] = std::max(0.f, ref[i] * scale[o] + shift[o]);
                }
                const Conv2dLayer layer =
                    make_conv2d(s, w.data(), with_bias ? bias.data() : nullptr, scale.data(), shift.data());
                std::vector<float> scratch(conv2d_scratch_floats(layer, cc.H, cc.W) + 1);
                std::vector<float> out(ref.size());
                conv2d_nhwc(layer, x.data(), cc.H, cc.W, out.data(), nullptr, true, scratch.data());
                expect_close(out, ref, red, cc.str() + " BN folded " + isa_name(isa) + (with_bias ? " +bias" : ""));
            }
        }
    }
}

namespace {

const ConvCase kGradCases[] = {
    {5, 7, 3, 2, 1, 9, 10},  {4, 6, 3, 1, 1, 7, 5},   {3, 8, 7, 2, 3, 11, 13}, {6, 5, 1, 2, 0, 8, 9},
    {6, 5, 1, 1, 0, 4, 7},   {17, 33, 3, 2, 1, 20, 20}, {33, 17, 3, 1, 1, 10, 10}, {2, 3, 5, 3, 2, 8, 7},
};

}  // namespace

TEST_CASE("conv2d input gradient matches the scatter reference and the adjoint identity") {
    IsaGuard guard;
    for (Isa isa : cpu_isas()) {
        REQUIRE(set_isa_limit(isa));
        for (int threads : {1, 2}) {
            set_num_threads(threads);
            for (const ConvCase& cc : kGradCases) {
                const Conv2dShape s{cc.cin, cc.cout, cc.k, cc.k, cc.stride, cc.pad};
                const int Ho = conv_out_size(cc.H, cc.k, cc.stride, cc.pad);
                const int Wo = conv_out_size(cc.W, cc.k, cc.stride, cc.pad);
                const auto w = random_vec(static_cast<size_t>(cc.cout * cc.cin * cc.k * cc.k), 10);
                const auto scale = random_vec(static_cast<size_t>(cc.cout), 11, 0.2f, 3.f);
                const auto dy = random_vec(static_cast<size_t>(Ho * Wo * cc.cout), 12);
                const auto x = random_vec(static_cast<size_t>(cc.H * cc.W * cc.cin), 13);
                const std::string what = cc.str() + " " + isa_name(isa) + " threads=" + std::to_string(threads);
                // Each dx element sums at most cout * kh * kw products.
                const int64_t red = static_cast<int64_t>(cc.cout) * cc.k * cc.k;

                std::vector<float> ref(x.size());
                conv2d_input_grad_reference_nhwc(s, w.data(), dy.data(), cc.H, cc.W, ref.data());
                const Conv2dInputGrad g = make_conv2d_input_grad(s, w.data(), nullptr);
                std::vector<float> scratch(conv2d_input_grad_scratch_floats(g, cc.H, cc.W));
                std::vector<float> dx(x.size(), std::nanf(""));
                conv2d_input_grad_nhwc(g, dy.data(), cc.H, cc.W, dx.data(), scratch.data());
                expect_close(dx, ref, red, what + " vs reference");

                // With a per-output-channel scale: the reference on scaled weights.
                std::vector<float> ws = w;
                const size_t per_o = static_cast<size_t>(cc.cin * cc.k * cc.k);
                for (size_t i = 0; i < ws.size(); ++i) ws[i] *= scale[i / per_o];
                std::vector<float> ref_s(x.size());
                conv2d_input_grad_reference_nhwc(s, ws.data(), dy.data(), cc.H, cc.W, ref_s.data());
                const Conv2dInputGrad gs = make_conv2d_input_grad(s, w.data(), scale.data());
                conv2d_input_grad_nhwc(gs, dy.data(), cc.H, cc.W, dx.data(), scratch.data());
                expect_close(dx, ref_s, red, what + " scaled vs reference");

                // Adjoint: <conv(x), dy> == <x, input_grad(dy)> for the (scaled, bias-free) conv.
                const Conv2dLayer layer = make_conv2d(s, w.data(), nullptr, scale.data(), nullptr);
                std::vector<float> cs(conv2d_scratch_floats(layer, cc.H, cc.W) + 1);
                std::vector<float> y(dy.size());
                conv2d_nhwc(layer, x.data(), cc.H, cc.W, y.data(), nullptr, false, cs.data());
                double lhs = 0, rhs = 0, mag = 0;
                for (size_t i = 0; i < y.size(); ++i) {
                    lhs += static_cast<double>(y[i]) * dy[i];
                    mag += std::fabs(static_cast<double>(y[i]) * dy[i]);
                }
                for (size_t i = 0; i < x.size(); ++i) rhs += static_cast<double>(x[i]) * dx[i];
                INFO(what << " <conv(x),dy>=" << lhs << " <x,grad(dy)>=" << rhs);
                CHECK(std::fabs(lhs - rhs) <= 1e-5 * std::sqrt(static_cast<double>(red)) * std::max(1.0, mag));
            }
        }
    }
}

TEST_CASE("the OOD head's gradient shapes at full size") {
    IsaGuard guard;
    set_num_threads(2);
    const ConvCase cases[] = {{256, 512, 3, 2, 1, 20, 20}, {512, 512, 3, 1, 1, 10, 10}};
    for (const ConvCase& cc : cases) {
        const Conv2dShape s{cc.cin, cc.cout, cc.k, cc.k, cc.stride, cc.pad};
        const int Ho = conv_out_size(cc.H, cc.k, cc.stride, cc.pad);
        const int Wo = conv_out_size(cc.W, cc.k, cc.stride, cc.pad);
        const auto w = random_vec(static_cast<size_t>(cc.cout * cc.cin * cc.k * cc.k), 20, -0.05f, 0.05f);
        const auto dy = random_vec(static_cast<size_t>(Ho * Wo * cc.cout), 21);
        std::vector<float> ref(static_cast<size_t>(cc.H * cc.W * cc.cin));
        conv2d_input_grad_reference_nhwc(s, w.data(), dy.data(), cc.H, cc.W, ref.data());
        const Conv2dInputGrad g = make_conv2d_input_grad(s, w.data(), nullptr);
        std::vector<float> scratch(conv2d_input_grad_scratch_floats(g, cc.H, cc.W));
        std::vector<float> dx(ref.size());
        conv2d_input_grad_nhwc(g, dy.data(), cc.H, cc.W, dx.data(), scratch.data());
        expect_close(dx, ref, static_cast<int64_t>(cc.cout) * cc.k * cc.k, cc.str());
    }
}

TEST_CASE("bad convolution arguments throw") {
    const std::vector<float> w(27, 1.f);
    CHECK_THROWS_AS(make_conv2d(Conv2dShape{0, 1, 3, 3, 1, 1}, w.data(), nullptr, nullptr, nullptr),
                    std::invalid_argument);
    CHECK_THROWS_AS(make_conv2d(Conv2dShape{3, 1, 3, 3, 1, 1}, nullptr, nullptr, nullptr, nullptr),
                    std::invalid_argument);
    const Conv2dLayer layer = make_conv2d(Conv2dShape{3, 1, 3, 3, 1, 1}, w.data(), nullptr, nullptr, nullptr);
    std::vector<float> in(3 * 4 * 4), out(16);
    CHECK_THROWS_AS(conv2d_nhwc(layer, nullptr, 4, 4, out.data(), nullptr, false, nullptr), std::invalid_argument);
    // A convolution whose column matrix is materialised needs its scratch.
    const std::vector<float> wbig(150 * 9, 1.f);
    const Conv2dLayer big = make_conv2d(Conv2dShape{150, 1, 3, 3, 1, 1}, wbig.data(), nullptr, nullptr, nullptr);
    REQUIRE(conv2d_scratch_floats(big, 4, 4) > 0);
    std::vector<float> inbig(150 * 4 * 4);
    CHECK_THROWS_AS(conv2d_nhwc(big, inbig.data(), 4, 4, out.data(), nullptr, false, nullptr), std::invalid_argument);
    CHECK_THROWS_AS(conv2d_scratch_floats(layer, 0, 4), std::invalid_argument);
    CHECK_THROWS_AS(make_conv2d_input_grad(Conv2dShape{3, 1, 3, 3, 0, 1}, w.data(), nullptr), std::invalid_argument);

    // The direct (tap) GEMM refuses a description that does not fit its weights.
    const PackedMatrix B = pack_weights(wbig.data(), 1, 144, 144);
    const std::vector<float> padded(16 * 6 * 6);
    const std::vector<int64_t> offsets(9, 0);
    DirectConvA a;
    a.in = padded.data();
    a.Ho = a.Wo = 4;
    a.Wp = 6;
    a.cin = 16;
    a.seg_offsets = offsets.data();
    a.seg_len = 16;
    gemm_packed_direct_conv(a, B, out.data(), 1);   // fits: 9 segments of 16
    DirectConvA bad = a;
    bad.seg_len = 10;   // does not divide K = 144
    CHECK_THROWS_AS(gemm_packed_direct_conv(bad, B, out.data(), 1), std::invalid_argument);
    bad = a;
    bad.in = nullptr;
    CHECK_THROWS_AS(gemm_packed_direct_conv(bad, B, out.data(), 1), std::invalid_argument);
    GemmEpilogue ep;
    ep.k_block = 40;   // K blocks that cut a segment
    CHECK_THROWS_AS(gemm_packed_direct_conv(a, B, out.data(), 1, ep), std::invalid_argument);
}
