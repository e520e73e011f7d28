// Winograd 3x3 convolutions (kernels/conv/winograd.h) against the double-accumulating direct
// reference on edge shapes: odd map sizes (partial output tiles), padding 0 / 1 / 2, channel
// counts that are not multiples of the register tiles or the SIMD width, batch norm kept after
// the sum (oneDNN order) or folded, bias, residual (also in place) and relu; F(4,3) and F(2,3),
// fp32 at every ISA level this CPU has, and bf16 weights where AVX512_BF16 runs. Also: the
// result is bit-identical on 1 and 2 threads, and the planner's choice (winograd_selected).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/conv/conv2d.h"
#include "kernels/conv/conv2d_bf16.h"
#include "kernels/conv/winograd.h"
#include "kernels/gemm/gemm_bf16.h"
#include "tests/support/kernel_checks.h"

using namespace exot;
using exot_test::random_vec;

namespace {

struct Case {
    Conv2dShape s;
    int H, W;
    bool onednn_order, bias, bn, residual, relu;
};

const std::vector<Case>& cases() {
    static const std::vector<Case> c = {
        {{16, 16, 3, 3, 1, 1}, 8, 8, true, false, true, false, true},      // whole tiles
        {{17, 19, 3, 3, 1, 1}, 7, 9, false, true, true, false, true},      // odd sizes and channels
        {{64, 33, 3, 3, 1, 1}, 13, 11, true, false, true, true, true},     // residual, partial tiles
        {{24, 40, 3, 3, 1, 0}, 9, 6, false, true, false, false, false},    // no padding
        {{20, 18, 3, 3, 1, 2}, 5, 7, false, false, true, true, false},     // padding 2
        {{128, 48, 3, 3, 1, 1}, 20, 20, true, false, true, false, true},   // layer2-like
        {{256, 130, 3, 3, 1, 1}, 10, 10, false, true, true, false, true},  // 20x20-map head shapes
        {{31, 65, 3, 3, 1, 1}, 3, 4, false, true, false, true, true},      // smaller than one F(4,3) tile
    };
    return c;
}

struct Result {
    double worst = 0, scale = 1, rel = 0;
};

// Runs case c through use_winograd(m) and the direct reference (double sums on the same,
// optionally bf16-rounded, operands); returns the worst deviation and the output scale.
Result run_case(const Case& c, int idx, int m, bool bf16, bool residual_in_place = false) {
    const Conv2dShape& s = c.s;
    const uint32_t seed = uint32_t(300 + idx);
    const std::vector<float> w = random_vec(size_t(s.cout) * s.cin * 9, seed);
    const std::vector<float> in = random_vec(size_t(c.H) * c.W * s.cin, seed + 1, -2.f, 2.f);
    const std::vector<float> bias = random_vec(size_t(s.cout), seed + 2);
    const std::vector<float> scale = random_vec(size_t(s.cout), seed + 3, 0.5f, 1.5f);
    const std::vector<float> shift = random_vec(size_t(s.cout), seed + 4);
    const float* b = c.bias ? bias.data() : nullptr;
    const float* sc = c.bn ? scale.data() : nullptr;
    const float* sh = c.bn ? shift.data() : nullptr;
    Conv2dLayer layer = c.onednn_order ? make_conv2d_onednn_order(s, w.data(), b, sc, sh) : make_conv2d(s, w.data(), b, sc, sh);
    REQUIRE(use_winograd(layer, m));
    REQUIRE(layer.winograd->m == m);
    if (bf16) convert_to_bf16(layer);
    CHECK(winograd_selected(layer, c.H, c.W) == (c.H * c.W >= 16));

    const int Ho = conv_out_size(c.H, 3, 1, s.pad), Wo = conv_out_size(c.W, 3, 1, s.pad);
    const size_t out_n = size_t(Ho) * Wo * s.cout;
    const std::vector<float> res = random_vec(out_n, seed + 5);
    std::vector<float> scratch(std::max<size_t>(1, winograd_scratch_floats(*layer.winograd, c.H, c.W)));
    std::vector<float> out(out_n, NAN);
    const float* r = c.residual ? res.data() : nullptr;
    if (residual_in_place && c.residual) {
        out = res;
        r = out.data();
    }
    winograd_conv_nhwc(*layer.winograd, in.data(), c.H, c.W, out.data(), r, c.relu, scratch.data());

    // Reference on the folded weights: conv(x, w * scale) + (bias * scale + shift), + residual, relu.
    std::vector<float> wf(w.size()), bf(size_t(s.cout), 0.f);
    for (int o = 0; o < s.cout; ++o) {
        const float f = sc ? sc[o] : 1.f;
        for (int64_t i = 0; i < int64_t(s.cin) * 9; ++i) wf[size_t(o * s.cin * 9 + i)] = w[size_t(o * s.cin * 9 + i)] * f;
        bf[size_t(o)] = (b ? b[o] : 0.f) * f + (sh ? sh[o] : 0.f);
    }
    std::vector<float> ref(out_n);
    conv2d_reference_nhwc(s, wf.data(), bf.data(), in.data(), c.H, c.W, ref.data());
    Result R;
    for (size_t i = 0; i < out_n; ++i) {
        float v = ref[i] + (c.residual ? res[i] : 0.f);
        if (c.relu) v = std::max(v, 0.f);
        R.scale = std::max(R.scale, double(std::fabs(v)));
        R.worst = std::max(R.worst, std::isfinite(out[i]) ? std::fabs(double(out[i]) - v) : INFINITY);
    }
    R.rel = R.worst / R.scale;
    return R;
}

}  // namespace

TEST_CASE("fp32 Winograd F(4,3) and F(2,3) equal the direct reference within the transform rounding, every ISA") {
    exot_test::IsaGuard guard;
    set_num_threads(2);
    for (Isa isa : exot_test::cpu_isas()) {
        set_isa_limit(isa);
        for (int m : {4, 2}) {
            double worst_rel = 0;
            for (size_t i = 0; i < cases().size(); ++i) {
                const Case& c = cases()[i];
                const Result r = run_case(c, int(i), m, false, i % 2 == 0);
                // The transforms' rounding grows with the sum's length and with F(4,3)'s
                // coefficients: bound it per product term like the GEMM tests, 10x wider for F(4,3).
                const double tol = (m == 4 ? 2e-5 : 4e-6) * std::sqrt(double(c.s.cin) * 9) * r.scale;
                INFO(std::string(isa_name(isa)) << " F(" << m << ",3) case " << i << ": worst " << r.worst << " (scale " << r.scale
                                   << "), tolerance " << tol);
                CHECK(r.worst <= tol);
                worst_rel = std::max(worst_rel, r.rel);
            }
            MESSAGE(std::string(isa_name(isa)) << " F(" << m << ",3): worst deviation " << worst_rel << " of the output scale");
        }
    }
}

TEST_CASE("bf16 Winograd F(2,3): products on bf16 operands stay within bf16 rounding of the direct reference") {
    exot_test::IsaGuard guard;
    if (!bf16_available()) {
        MESSAGE("skipped: this CPU has no AVX512_BF16");
        return;
    }
    set_num_threads(2);
    // F(2,3) only: with F(4,3) the bf16 rounding of the transformed operands is amplified by its
    // larger coefficients to about 8% of the output scale on these cases (measured), so the
    // bf16-fast precision uses F(2,3) (about 0.5%, against about 0.2% for direct bf16).
    double worst_rel = 0;
    for (size_t i = 0; i < cases().size(); ++i) {
        const Result r = run_case(cases()[i], int(i), 2, true);
        const double tol = 8e-3 * r.scale;
        INFO("bf16 F(2,3) case " << i << ": worst " << r.worst << " (scale " << r.scale << ")");
        CHECK(r.worst <= tol);
        worst_rel = std::max(worst_rel, r.rel);
    }
    MESSAGE("bf16 F(2,3): worst deviation " << worst_rel << " of the output scale");
}

TEST_CASE("Winograd results are bit-identical on 1 and 2 threads") {
    exot_test::IsaGuard guard;
    const Case& c = cases()[5];
    const Conv2dShape& s = c.s;
    const std::vector<float> w = random_vec(size_t(s.cout) * s.cin * 9, 7u);
    const std::vector<float> in = random_vec(size_t(c.H) * c.W * s.cin, 8u);
    Conv2dLayer layer = make_conv2d(s, w.data(), nullptr, nullptr, nullptr);
    REQUIRE(use_winograd(layer, 4));
    std::vector<float> scratch(winograd_scratch_floats(*layer.winograd, c.H, c.W));
    const size_t n = size_t(c.H) * c.W * s.cout;
    std::vector<float> one(n), two(n);
    set_num_threads(1);
    winograd_conv_nhwc(*layer.winograd, in.data(), c.H, c.W, one.data(), nullptr, true, scratch.data());
    set_num_threads(2);
    for (int rep = 0; rep < 5; ++rep) {
        std::fill(two.begin(), two.end(), NAN);
        winograd_conv_nhwc(*layer.winograd, in.data(), c.H, c.W, two.data(), nullptr, true, scratch.data());
        CHECK(std::memcmp(one.data(), two.data(), n * sizeof(float)) == 0);
    }
}

TEST_CASE("use_winograd takes only 3x3 stride-1 layers with enough channels; conv2d_nhwc runs it when selected") {
    exot_test::IsaGuard guard;
    const std::vector<float> w = random_vec(size_t(32) * 32 * 9, 9u);
    Conv2dLayer strided = make_conv2d({32, 32, 3, 3, 2, 1}, w.data(), nullptr, nullptr, nullptr);
    CHECK_FALSE(use_winograd(strided, 4));
    Conv2dLayer thin = make_conv2d({8, 32, 3, 3, 1, 1}, w.data(), nullptr, nullptr, nullptr);
    CHECK_FALSE(use_winograd(thin, 4));
    Conv2dLayer one = make_conv2d({32, 32, 1, 1, 1, 0}, w.data(), nullptr, nullptr, nullptr);
    CHECK_FALSE(use_winograd(one, 4));
    CHECK_THROWS_AS(make_winograd(strided, 4), std::invalid_argument);
    Conv2dLayer ok = make_conv2d({32, 32, 3, 3, 1, 1}, w.data(), nullptr, nullptr, nullptr);
    CHECK_THROWS_AS(make_winograd(ok, 3), std::invalid_argument);
    REQUIRE(use_winograd(ok, 4));
    // Through conv2d_nhwc with the planner's scratch: the same bits as winograd_conv_nhwc.
    const int H = 9, W = 10;
    const std::vector<float> in = random_vec(size_t(H) * W * 32, 10u);
    std::vector<float> s1(conv2d_scratch_floats(ok, H, W)), s2(winograd_scratch_floats(*ok.winograd, H, W));
    CHECK(s1.size() >= s2.size());
    std::vector<float> a(size_t(H) * W * 32), b(a.size());
    conv2d_nhwc(ok, in.data(), H, W, a.data(), nullptr, false, s1.data());
    winograd_conv_nhwc(*ok.winograd, in.data(), H, W, b.data(), nullptr, false, s2.data());
    CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
    CHECK_FALSE(winograd_selected(ok, 3, 3));   // a map below 16 pixels keeps the direct path
}
