// Convolutions switched to int8 (kernels/conv/conv2d_int8.h) against the direct reference
// convolution with the batch norm and bias folded: every row path an int8 layer takes (1x1 in
// place, strided 1x1, generated and materialised rows, the 7x7 stem), at every int8 kernel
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
        {{64, 40, 3, 3, 1, 1}, 10, 9, true},      // 3x3: generated rows
        {{160, 36, 3, 3, 2, 1}, 9, 12, false},    // K = 1440: materialised rows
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
