// The benchmark's baseline path (bench/openblas_baseline.h): its kernel set runs GEMMs and
// convolutions through OpenBLAS and must give our kernels' results within fp32 rounding,
// kernel by kernel (every epilogue and convolution path) and for the whole tiny model.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "bench/openblas_baseline.h"
#include "engine/thread_pool.h"
#include "kernels/conv/conv2d.h"
#include "kernels/conv/gemm_kernel_set.h"
#include "tests/support/kernel_checks.h"
#include "tests/support/test_support.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/io/image_codec.h"

using namespace exot;

namespace {

using exot_test::random_vec;

// Both results against each other, relative to their scale and the reduction length.
void expect_close(const std::vector<float>& got, const std::vector<float>& ref, int64_t reduction,
                  const std::string& what) {
    exot_test::check_close_to_scale(got, ref, reduction, what);
    for (float v : got) REQUIRE(std::isfinite(v));
}

struct PoolGuard {
    explicit PoolGuard(int threads) { set_num_threads(threads); }
    ~PoolGuard() { set_num_threads(1); }
};

}  // namespace

TEST_CASE("the baseline is a kernel set of its own, one baseline at a time") {
    REQUIRE(openblas_baseline_available());
    {
        ScopedOpenBlasBaseline base(2);
        CHECK(&base.kernels() != &our_gemm_kernels());
        CHECK((base.kernels().gemm_packed != our_gemm_kernels().gemm_packed));
        CHECK(base.description().find("threads") != std::string::npos);
        CHECK_THROWS(ScopedOpenBlasBaseline(1));   // one at a time
    }
    CHECK_NOTHROW(ScopedOpenBlasBaseline(1));   // gone with the first one
}

TEST_CASE("baseline gemm_packed equals ours with every epilogue") {
    PoolGuard pool(2);
    const int64_t M = 37, N = 70, K = 131;
    const std::vector<float> A = random_vec(size_t(M * K), 1), W = random_vec(size_t(N * K), 2);
    const std::vector<float> bias = random_vec(size_t(N), 3), scale = random_vec(size_t(N), 4, 0.5f, 2.f),
                             shift = random_vec(size_t(N), 5), res = random_vec(size_t(M * N), 6);
    const PackedMatrix B = pack_weights(W.data(), N, K, K);
    for (int variant = 0; variant < 6; ++variant) {
        GemmEpilogue ep;
        std::vector<float> init = variant == 5 ? res : std::vector<float>(size_t(M * N), NAN);
        if (variant >= 1) ep.bias = bias.data();
        if (variant >= 2) ep.relu = true;
        if (variant == 3 || variant == 4) {
            ep.residual = res.data();
            ep.ldr = N;
        }
        if (variant == 4) {
            ep.post_scale = scale.data();
            ep.post_shift = shift.data();
        }
        std::vector<float> ours = init, base = init;
        if (variant == 5) {   // the residual is C itself
            ep.residual = ours.data();
            ep.ldr = N;
        }
        gemm_packed(M, A.data(), K, B, ours.data(), N, ep);
        {
            ScopedOpenBlasBaseline b(2);
            if (variant == 5) ep.residual = base.data();
            b.kernels().gemm_packed(M, A.data(), K, B, base.data(), N, ep);
        }
        expect_close(base, ours, K, "epilogue variant " + std::to_string(variant));
    }
}

TEST_CASE("baseline general gemm equals ours, B plain and transposed") {
    PoolGuard pool(2);
    const int64_t M = 19, N = 23, K = 45;
    const std::vector<float> A = random_vec(size_t(M * K), 7), B = random_vec(size_t(N * K), 8),
                             C0 = random_vec(size_t(M * N), 9);
    for (bool trans : {false, true}) {
        std::vector<float> ours = C0, base = C0;
        const int64_t ldb = trans ? K : N;
        gemm(M, N, K, A.data(), K, B.data(), ldb, trans, ours.data(), N, 0.5f, 0.25f);
        {
            ScopedOpenBlasBaseline b(2);
            b.kernels().gemm(M, N, K, A.data(), K, B.data(), ldb, trans, base.data(), N, 0.5f, 0.25f);
        }
        expect_close(base, ours, K, trans ? "B transposed" : "B plain");
    }
}

TEST_CASE("baseline convolutions equal ours on every path") {
    PoolGuard pool(2);
    struct Case {
        int cin, cout, k, stride, pad, H, W;
        bool onednn, bias, bn;
    };
    const Case cases[] = {
        {3, 16, 7, 2, 3, 21, 18, true, false, true},     // the stem
        {32, 32, 3, 1, 1, 9, 11, true, false, true},     // 3x3 in channel blocks of 16
        {32, 48, 3, 2, 1, 10, 9, true, false, true},     // strided 3x3
        {32, 64, 1, 1, 0, 8, 7, true, false, true},      // 1x1: the input is A
        {32, 64, 1, 2, 0, 8, 7, true, false, true},      // strided 1x1 (downsample)
        {64, 24, 1, 1, 0, 6, 6, true, true, false},      // 1x1 with its bias as a weight row
        {24, 40, 3, 1, 1, 7, 8, false, true, true},      // folded batch norm
    };
    for (const Case& t : cases) {
        const Conv2dShape s{t.cin, t.cout, t.k, t.k, t.stride, t.pad};
        const std::vector<float> w = random_vec(size_t(t.cout) * t.cin * t.k * t.k, 11),
                                 b = random_vec(size_t(t.cout), 12), sc = random_vec(size_t(t.cout), 13, 0.5f, 2.f),
                                 sh = random_vec(size_t(t.cout), 14), in = random_vec(size_t(t.H) * t.W * t.cin, 15);
        const Conv2dLayer c = t.onednn ? make_conv2d_onednn_order(s, w.data(), t.bias ? b.data() : nullptr,
                                                                  t.bn ? sc.data() : nullptr, t.bn ? sh.data() : nullptr)
                                       : make_conv2d(s, w.data(), t.bias ? b.data() : nullptr,
                                                     t.bn ? sc.data() : nullptr, t.bn ? sh.data() : nullptr);
        const int Ho = conv_out_size(t.H, t.k, t.stride, t.pad), Wo = conv_out_size(t.W, t.k, t.stride, t.pad);
        const std::vector<float> res = random_vec(size_t(Ho) * Wo * t.cout, 16);
        std::vector<float> scratch(conv2d_scratch_floats(c, t.H, t.W) + 1);
        std::vector<float> ours(res.size()), base(res.size());
        conv2d_nhwc(c, in.data(), t.H, t.W, ours.data(), res.data(), true, scratch.data());
        {
            ScopedOpenBlasBaseline bl(2);
            bl.kernels().conv2d(c, in.data(), t.H, t.W, base.data(), res.data(), true, nullptr);
        }
        const std::string what = std::to_string(t.k) + "x" + std::to_string(t.k) + "/s" + std::to_string(t.stride) +
                                 " " + std::to_string(t.cin) + "->" + std::to_string(t.cout);
        expect_close(base, ours, int64_t(t.cin) * t.k * t.k, what);
    }
}

TEST_CASE("the tiny model through the baseline gives our boxes and scores") {
    PoolGuard pool(2);
    auto weights = ExotWeights::load(exot_test::testdata_dir() + "/tiny.exot");
    auto frame = [](int i) {
        char name[32];
        std::snprintf(name, sizeof name, "/frame_%04d.png", i);
        return load_image(std::string(EXOT_SOURCE_DIR) + "/data/demo_clip" + name);
    };
    const Box init{32, 102, 56, 56};   // data/demo_clip/init.txt
    std::vector<Image> frames;
    for (int i = 1; i <= 12; ++i) frames.push_back(frame(i));

    // Ours free-running; the baseline replays our crops and template updates, so both see
    // the same inputs on every frame.
    TrackingLoop ours(weights);
    std::vector<FrameResult> a{ours.initialize(frames[0], init)};
    std::vector<std::vector<float>> feat_a;
    for (size_t i = 1; i < frames.size(); ++i) {
        a.push_back(ours.track(frames[i]));
        const float* f = ours.network().search_feat();
        feat_a.emplace_back(f, f + ours.network().search_tokens() * ours.network().config().hidden_dim);
    }
    ScopedOpenBlasBaseline baseline(2);
    TrackerOptions base_opt;
    base_opt.gemm_kernels = &baseline.kernels();
    TrackingLoop base(weights, base_opt);
    base.initialize(frames[0], init);
    double feat_diff = 0;
    for (size_t i = 1; i < frames.size(); ++i) {
        const FrameResult r = base.track_from(frames[i], a[i].crop_state, a[i].template_updated);
        INFO("frame " << i);
        for (int k = 0; k < 4; ++k) CHECK(std::abs(r.pred[k] - a[i].pred[k]) <= 1e-4);
        CHECK(std::abs(r.conf_logit - a[i].conf_logit) <= 1e-4 * std::max(1.f, std::abs(a[i].conf_logit)));
        CHECK(std::abs(r.score - a[i].score) <= 1e-4 * std::max(1.f, std::abs(a[i].score)));
        CHECK(std::abs(r.score_perturbed - a[i].score_perturbed) <= 1e-3 * std::max(1.f, std::abs(a[i].score)));
        CHECK(r.template_updated == a[i].template_updated);
        const float* f = base.network().search_feat();
        const std::vector<float>& fa = feat_a[i - 1];
        const double scale = std::max(1.0, exot_test::max_abs(fa.data(), fa.size()));
        const double d = exot_test::max_abs_diff(f, fa.data(), fa.size());
        CHECK(d <= 1e-4 * scale);
        feat_diff = std::max(feat_diff, d);
    }
    // Another summation order somewhere in thousands of values: the baseline really ran.
    CHECK(feat_diff > 0);
}
