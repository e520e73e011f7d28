// Convolutions switched to int8 (kernels/conv/conv2d_int8.h) against the direct reference
// convolution with the batch norm and bias folded: every row path an int8 layer takes (1x1 in
// place, strided 1x1, generated and materialised rows, the 7x7 stem) and the tap path, at every int8 kernel
// level this CPU has, within the quantisation error; and the batch norm folded before the
// weights are quantised (a per-channel scale spread over 100x stays as accurate).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/conv/conv2d.h"
#include "kernels/conv/conv2d_int8.h"
#include "kernels/gemm/gemm_int8.h"
#include "tests/support/kernel_checks.h"

using namespace exot;
using exot_test::RestoreRuntime;
using exot_test::random_vec;

namespace {

std::vector<Isa> int8_levels() {
    std::vector<Isa> v{Isa::Scalar};
    if (isa_supported(Isa::Avx2)) v.push_back(Isa::Avx2);
    if (isa_supported(Isa::AvxVnni)) v.push_back(Isa::AvxVnni);
    else MESSAGE("skipped the AVX-VNNI level: this CPU has no AVX-VNNI");
    if (isa_supported(Isa::Avx512) && cpu_features().avx512_vnni) v.push_back(Isa::Avx512);
    else MESSAGE("skipped the AVX512_VNNI level: this CPU has none");
    return v;
}

}  // namespace

TEST_CASE("int8 convolutions equal the reference within the quantisation error, batch norm folded first") {
    RestoreRuntime restore;
    struct Case {
        Conv2dShape s;
        int H, W;
        bool relu_input;
    };
    const std::vector<Case> cases = {
        {{32, 24, 1, 1, 1, 0}, 9, 7, true},       // 1x1: A read in place
        {{40, 48, 1, 1, 2, 0}, 11, 10, true},     // strided 1x1: gathered rows
        {{24, 40, 3, 3, 1, 1}, 10, 9, true},      // 3x3 over 24 channels: generated rows
        {{152, 36, 3, 3, 2, 1}, 9, 12, false},    // K = 1368: materialised rows
        {{64, 40, 3, 3, 1, 1}, 10, 9, true},      // 3x3 over 16n channels: the tap path, one code
        {{160, 36, 3, 3, 2, 1}, 9, 12, false},    // strided taps
        {{3, 16, 7, 7, 2, 3}, 23, 21, false},     // the stem
    };
    for (Isa level : int8_levels()) {
        REQUIRE(set_isa_limit(level));
        for (int threads : {1, 2}) {
            set_num_threads(threads);
            for (const Case& c : cases) {
                const Conv2dShape& s = c.s;
                const size_t per_out = size_t(s.cin) * s.kh * s.kw;
                std::vector<float> w = random_vec(per_out * s.cout, 5u + uint32_t(s.cin), -0.5f, 0.5f);
                std::vector<float> bias = random_vec(size_t(s.cout), 6u), scale = random_vec(size_t(s.cout), 7u, 0.02f, 2.f),
                                   shift = random_vec(size_t(s.cout), 8u);
                std::vector<float> in = random_vec(size_t(c.H) * c.W * s.cin, 9u, c.relu_input ? 0.f : -1.f, 1.f);
                Conv2dLayer layer = make_conv2d(s, w.data(), bias.data(), scale.data(), shift.data());
                convert_to_int8(layer);
                REQUIRE(layer.w.int8() != nullptr);
                CHECK(layer.bn_scale.empty());
                const int Ho = conv_out_size(c.H, s.kh, s.stride, s.pad), Wo = conv_out_size(c.W, s.kw, s.stride, s.pad);
                std::vector<float> out(size_t(Ho) * Wo * s.cout), ref(out.size());
                std::vector<float> scratch(conv2d_scratch_floats(layer, c.H, c.W) + 16);
                conv2d_nhwc(layer, in.data(), c.H, c.W, out.data(), nullptr, false, scratch.data());
                // The reference: fp32 weights with the batch norm folded, in double.
                std::vector<float> wf(w.size()), bf(size_t(s.cout));
                for (int o = 0; o < s.cout; ++o) {
                    for (size_t i = 0; i < per_out; ++i) wf[o * per_out + i] = w[o * per_out + i] * scale[size_t(o)];
                    bf[size_t(o)] = bias[size_t(o)] * scale[size_t(o)] + shift[size_t(o)];
                }
                conv2d_reference_nhwc(s, wf.data(), bf.data(), in.data(), c.H, c.W, ref.data());
                // Relative L2 error per output channel (the scales differ 100x between channels).
                double worst = 0;
                for (int o = 0; o < s.cout; ++o) {
                    double num = 0, den = 0;
                    for (int p = 0; p < Ho * Wo; ++p) {
                        const double r = ref[size_t(p) * s.cout + o] - bf[size_t(o)];   // the product, without the bias
                        const double d = out[size_t(p) * s.cout + o] - ref[size_t(p) * s.cout + o];
                        num += d * d;
                        den += r * r;
                    }
                    worst = std::max(worst, std::sqrt(num / std::max(den, 1e-30)));
                }
                INFO(isa_name(level) << " threads " << threads << " " << s.cin << "->" << s.cout << " " << s.kh << "x"
                                     << s.kw << "/" << s.stride << ": worst channel rel. L2 " << worst);
                CHECK(worst < (level == Isa::Avx2 ? 0.03 : 0.015));
                CHECK(worst > 1e-5);   // quantised at all
            }
        }
    }
}

// The tap path exactly: its sums against integer sums of the same codes (the input coded once
// by int8_tensor_code, the border its zero point, the weights' quantised values) dequantised by
// the kernels' formula; only the float rounding of the dequantisation may differ. Shapes with
// partial tiles, 1-3 pixel rows (the short-row kernels), several segments per tap (cin 512:
// two of 256), stride 2, and oneDNN's blocked K order (reordered when quantised).
TEST_CASE("the int8 tap path sums exactly the codes of its one-scale input") {
    RestoreRuntime restore;
    struct Case {
        Conv2dShape s;
        int H, W;
        bool onednn_order;
    };
    const std::vector<Case> cases = {
        {{16, 32, 3, 3, 1, 1}, 7, 5, false},
        {{64, 48, 3, 3, 1, 1}, 6, 17, true},
        {{32, 16, 3, 3, 2, 1}, 9, 9, true},
        {{48, 33, 3, 3, 1, 1}, 3, 2, false},
        {{512, 40, 3, 3, 1, 1}, 4, 3, false},
        {{32, 24, 5, 5, 1, 2}, 8, 15, false},
    };
    for (Isa level : int8_levels()) {
        REQUIRE(set_isa_limit(level));
        for (int threads : {1, 2}) {
            set_num_threads(threads);
            for (const Case& c : cases) {
                const Conv2dShape& s = c.s;
                REQUIRE(int8_tap_path(s));
                const size_t per_out = size_t(s.cin) * s.kh * s.kw;
                std::vector<float> w = random_vec(per_out * s.cout, 11u + uint32_t(s.cin), -0.5f, 0.5f);
                std::vector<float> bias = random_vec(size_t(s.cout), 12u);
                std::vector<float> in = random_vec(size_t(c.H) * c.W * s.cin, 13u, -0.3f, 1.f);
                Conv2dLayer layer = c.onednn_order ? make_conv2d_onednn_order(s, w.data(), bias.data(), nullptr, nullptr)
                                                   : make_conv2d(s, w.data(), bias.data(), nullptr, nullptr);
                convert_to_int8(layer);
                const PackedInt8* q = layer.w.int8();
                REQUIRE(q != nullptr);
                CHECK(layer.cblock == 0);   // (ky, kx, ci) order
                const int Ho = conv_out_size(c.H, s.kh, s.stride, s.pad), Wo = conv_out_size(c.W, s.kw, s.stride, s.pad);
                std::vector<float> out(size_t(Ho) * Wo * s.cout);
                std::vector<float> scratch(conv2d_scratch_floats(layer, c.H, c.W) + 16);
                conv2d_nhwc(layer, in.data(), c.H, c.W, out.data(), nullptr, true, scratch.data());
                const Int8Code code = int8_tensor_code(in.data(), int64_t(in.size()));
                std::vector<uint8_t> codes(in.size());
                int8_quantize_with(code, in.data(), int64_t(in.size()), codes.data());
                double worst = 0, top = 0;
                for (int oy = 0; oy < Ho; ++oy)
                    for (int ox = 0; ox < Wo; ++ox)
                        for (int o = 0; o < s.cout; ++o) {
                            int64_t acc = 0, wsum = 0;
                            for (int ky = 0; ky < s.kh; ++ky)
                                for (int kx = 0; kx < s.kw; ++kx)
                                    for (int ci = 0; ci < s.cin; ++ci) {
                                        const int iy = oy * s.stride - s.pad + ky, ix = ox * s.stride - s.pad + kx;
                                        const bool inside = iy >= 0 && iy < c.H && ix >= 0 && ix < c.W;
                                        const int x = inside ? codes[(size_t(iy) * c.W + ix) * s.cin + ci] : code.zero;
                                        const int wq = q->q((int64_t(ky) * s.kw + kx) * s.cin + ci, o);
                                        acc += int64_t(x) * wq;
                                        wsum += wq;
                                    }
                            const double v = std::max(
                                0.0, double(acc - int64_t(code.zero) * wsum) * double(code.scale) * double(q->scale[size_t(o)]) +
                                         double(bias[size_t(o)]));
                            const double got = out[(size_t(oy) * Wo + ox) * s.cout + o];
                            worst = std::max(worst, std::abs(got - v));
                            top = std::max(top, std::abs(v));
                        }
                INFO(isa_name(level) << " threads " << threads << " " << s.cin << "->" << s.cout << " " << s.kh << "x"
                                     << s.kw << "/" << s.stride << " on " << c.H << "x" << c.W << ": worst "
                                     << worst << " of max " << top);
                CHECK(top > 0);
                CHECK(worst <= 1e-5 * top);
            }
        }
    }
}
