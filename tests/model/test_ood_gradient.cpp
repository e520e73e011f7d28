// The hand-derived input gradient of the OOD head against central finite differences of a
// plain double-precision evaluation of the same head, on a small random head whose input has
// an odd size (the stride-2 convolution has a ragged edge), for every ODIN version and ISA.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "tests/support/kernel_checks.h"
#include "tracker/model/ood_gradient.h"

using namespace exot;
using namespace exot_test;

namespace {

// Raw parameters of a small head, kept alive for the weights that point into them.
struct SmallHead {
    int n = 7, c = 5, r = 6, m1 = 7, m2 = 4, k = 3;
    std::vector<float> conv1, conv2, fc1, fc1b, fc2, fc2b, h, hb, gw;
    FoldedBatchNorm bn1, bn2;
    float g_bias = 0.1f, g_scale = 1.3f, g_shift = -0.2f;
    OodHeadType type = OodHeadType::Ori;
    bool has_reduce = true;   // false: the MLP-only head of hs, input [c]

    explicit SmallHead(uint32_t seed, OodHeadType t = OodHeadType::Ori, bool reduce = true) : type(t), has_reduce(reduce) {
        std::mt19937 rng(seed);
        conv1 = random_vec(size_t(r) * c * 9, rng, -0.4f, 0.4f);
        conv2 = random_vec(size_t(r) * r * 9, rng, -0.4f, 0.4f);
        bn1 = {random_vec(size_t(r), rng, 0.5f, 1.5f), random_vec(size_t(r), rng, -0.2f, 0.2f)};
        bn2 = {random_vec(size_t(r), rng, 0.5f, 1.5f), random_vec(size_t(r), rng, -0.2f, 0.2f)};
        fc1 = random_vec(size_t(m1) * (has_reduce ? r : c), rng, -0.6f, 0.6f);
        fc1b = random_vec(size_t(m1), rng, -0.1f, 0.3f);
        fc2 = random_vec(size_t(m2) * m1, rng, -0.6f, 0.6f);
        fc2b = random_vec(size_t(m2), rng, -0.1f, 0.3f);
        h = random_vec(size_t(k) * m2, rng, -1.f, 1.f);
        hb = random_vec(size_t(k), rng, -0.1f, 0.1f);
        gw = random_vec(size_t(m2), rng, -1.f, 1.f);
    }

    OodHeadParams params() const {
        OodHeadParams p;
        p.type = type;
        p.has_reduce = has_reduce;
        p.in_size = n;
        p.in_channels = c;
        p.reduce = r;
        p.mlp1 = m1;
        p.mlp2 = m2;
        p.classes = k;
        p.conv1_oihw = conv1.data();
        p.conv2_oihw = conv2.data();
        p.bn1 = bn1;
        p.bn2 = bn2;
        p.fc1_weight = fc1.data();
        p.fc1_bias = fc1b.data();
        p.fc2_weight = fc2.data();
        p.fc2_bias = fc2b.data();
        p.h_weight = h.data();
        p.h_bias = hb.data();
        p.g_weight = type == OodHeadType::Cls ? nullptr : gw.data();
        p.g_bias = g_bias;
        p.g_bn_scale = g_scale;
        p.g_bn_shift = g_shift;
        return p;
    }

    // 3x3 convolution, pad 1, then the batch norm, in double; in [H, W, ci] -> out [Ho, Wo, r].
    void conv_bn(const std::vector<double>& in, int H, int ci, int stride, const std::vector<float>& w,
                 const FoldedBatchNorm& bn, std::vector<double>& out, int& Ho) const {
        Ho = (H + 2 - 3) / stride + 1;
        out.assign(size_t(Ho) * Ho * r, 0.0);
        for (int oy = 0; oy < Ho; ++oy)
            for (int ox = 0; ox < Ho; ++ox)
                for (int o = 0; o < r; ++o) {
                    double acc = 0;
                    for (int ky = 0; ky < 3; ++ky)
                        for (int kx = 0; kx < 3; ++kx) {
                            const int iy = oy * stride - 1 + ky, ix = ox * stride - 1 + kx;
                            if (iy < 0 || iy >= H || ix < 0 || ix >= H) continue;
                            for (int i = 0; i < ci; ++i)
                                acc += double(w[size_t(((o * ci + i) * 3 + ky) * 3 + kx)]) *
                                       in[size_t((iy * H + ix) * ci + i)];
                        }
                    out[size_t((oy * Ho + ox) * r + o)] = acc * bn.scale[size_t(o)] + bn.shift[size_t(o)];
                }
    }

    // The score S(x) of a version (max f, max h or g), evaluated in double from the raw parameters.
    // Per head type: ori h = W_h u + b; cos h_k = n(u) . n(W_h[k]) with n(v) = v / (|v| + 1e-4);
    // euc h_k = -mean_j (u_j - W_h[k][j])^2; cls: the score is max h (no g).
    double score(const std::vector<double>& x, OdinVersion v) const {
        std::vector<double> pooled = x;   // without reduce the MLP reads the input vector
        if (has_reduce) {
            std::vector<double> a1, a2;
            int h1 = 0, h2 = 0;
            conv_bn(x, n, c, 2, conv1, bn1, a1, h1);
            for (double& e : a1) e = std::max(e, 0.0);
            conv_bn(a1, h1, r, 1, conv2, bn2, a2, h2);
            pooled.assign(size_t(r), 0.0);
            for (int p = 0; p < h2 * h2; ++p)
                for (int o = 0; o < r; ++o) pooled[size_t(o)] += a2[size_t(p * r + o)] / (h2 * h2);
        }
        auto linear = [](const std::vector<double>& in, const std::vector<float>& W, const float* b, int out_n) {
            std::vector<double> o(static_cast<size_t>(out_n));
            for (int i = 0; i < out_n; ++i) {
                double acc = b ? b[i] : 0.0;
                for (size_t j = 0; j < in.size(); ++j) acc += double(W[size_t(i) * in.size() + j]) * in[j];
                o[size_t(i)] = acc;
            }
            return o;
        };
        std::vector<double> z1 = linear(pooled, fc1, fc1b.data(), m1);
        for (double& e : z1) e = std::max(e, 0.0);
        std::vector<double> u = linear(z1, fc2, fc2b.data(), m2);
        for (double& e : u) e = std::max(e, 0.0);
        std::vector<double> hh = linear(u, h, hb.data(), k);
        if (type == OodHeadType::Cos) {
            double nu = 0;
            for (double e : u) nu += e * e;
            nu = std::sqrt(nu) + 1e-4;
            for (int i = 0; i < k; ++i) {
                double nw = 0, dot = 0;
                for (int j = 0; j < m2; ++j) nw += double(h[size_t(i * m2 + j)]) * h[size_t(i * m2 + j)];
                nw = std::sqrt(nw) + 1e-4;
                for (int j = 0; j < m2; ++j) dot += u[size_t(j)] / nu * (double(h[size_t(i * m2 + j)]) / nw);
                hh[size_t(i)] = dot;
            }
        } else if (type == OodHeadType::Euc) {
            for (int i = 0; i < k; ++i) {
                double acc = 0;
                for (int j = 0; j < m2; ++j) acc += std::pow(u[size_t(j)] - h[size_t(i * m2 + j)], 2);
                hh[size_t(i)] = -acc / m2;
            }
        }
        if (type == OodHeadType::Cls) return *std::max_element(hh.begin(), hh.end());
        double lin = g_bias;
        for (int j = 0; j < m2; ++j) lin += double(gw[size_t(j)]) * u[size_t(j)];
        const double g = 1.0 / (1.0 + std::exp(-(lin * g_scale + g_shift)));
        if (v == OdinVersion::G) return g;
        double best = -1e300;
        for (double e : hh) best = std::max(best, v == OdinVersion::H ? e : e / g);
        return best;
    }
};

const char* name(OdinVersion v) { return odin_version_name(v); }

}  // namespace

TEST_CASE("OOD head input gradient equals central finite differences") {
    IsaGuard guard;
    double worst = 0;   // max over all cases of max|grad - fd| / max|fd|
    for (uint32_t seed : {3u, 11u}) {
        const SmallHead ref(seed);
        std::mt19937 rng(seed + 100);
        const std::vector<float> xf = random_vec(size_t(ref.n) * ref.n * ref.c, rng, -1.f, 1.f);
        const std::vector<double> xd(xf.begin(), xf.end());
        for (Isa isa : cpu_isas()) {
            set_isa_limit(isa);
            for (int threads : {1, 2}) {
                set_num_threads(threads);
                LayerStore store;
                const OodHeadWeights w = make_ood_head_weights(ref.params(), store);
                OodHead head(w);
                OodGradient grad(w);
                head.forward(xf.data());
                // The float head agrees with the double evaluation (the FD reference is the same function).
                CHECK(double(head.g()) == doctest::Approx(ref.score(xd, OdinVersion::G)).epsilon(1e-5));
                // The test must exercise both sides of the ReLUs.
                int on = 0, total = 0;
                const int r1 = (ref.n + 2 - 3) / 2 + 1;
                for (int i = 0; i < r1 * r1 * ref.r; ++i, ++total) on += head.conv1_out()[i] > 0;
                CHECK(on > total / 5);
                CHECK(on < total * 4 / 5);

                for (OdinVersion v : {OdinVersion::Ori, OdinVersion::H, OdinVersion::G}) {
                    CAPTURE(seed);
                    CAPTURE(isa_name(isa));
                    CAPTURE(threads);
                    CAPTURE(name(v));
                    std::vector<float> gr(xf.size(), NAN);
                    grad.input_gradient(head, v, gr.data());
                    CHECK(odin_score(head, v, nullptr) ==
                          doctest::Approx(ref.score(xd, v)).epsilon(1e-5));
                    // d(-S)/dx by central differences; double evaluation keeps the step's error ~1e-10.
                    const double step = 1e-6;
                    std::vector<double> fd(xf.size());
                    std::vector<double> xp = xd;
                    for (size_t i = 0; i < xd.size(); ++i) {
                        xp[i] = xd[i] + step;
                        const double up = ref.score(xp, v);
                        xp[i] = xd[i] - step;
                        const double dn = ref.score(xp, v);
                        xp[i] = xd[i];
                        fd[i] = -(up - dn) / (2 * step);
                    }
                    double scale = 0, err = 0;
                    for (size_t i = 0; i < fd.size(); ++i) {
                        scale = std::max(scale, std::fabs(fd[i]));
                        err = std::max(err, std::fabs(double(gr[i]) - fd[i]));
                    }
                    INFO("max |grad - fd| " << err << " max |fd| " << scale);
                    CHECK(scale > 1e-3);
                    CHECK(err <= 1e-4 * scale);
                    worst = std::max(worst, err / scale);
                }
            }
        }
    }
    std::printf("  worst max|grad - fd| / max|fd| over versions, ISAs and threads: %.3g\n", worst);
}

TEST_CASE("cos, euc, cls and MLP-only (hs) heads: input gradient equals central finite differences") {
    IsaGuard guard;
    struct Kind { OodHeadType type; bool reduce; };
    for (const Kind kind : {Kind{OodHeadType::Cos, true}, Kind{OodHeadType::Euc, true}, Kind{OodHeadType::Cls, true},
                            Kind{OodHeadType::Ori, false}}) {
        double worst = 0;
        for (uint32_t seed : {3u, 11u}) {
            const SmallHead ref(seed, kind.type, kind.reduce);
            std::mt19937 rng(seed + 100);
            const size_t count = kind.reduce ? size_t(ref.n) * ref.n * ref.c : size_t(ref.c);
            const std::vector<float> xf = random_vec(count, rng, -1.f, 1.f);
            const std::vector<double> xd(xf.begin(), xf.end());
            for (Isa isa : cpu_isas()) {
                set_isa_limit(isa);
                LayerStore store;
                const OodHeadWeights w = make_ood_head_weights(ref.params(), store);
                REQUIRE(w.input_count() == int64_t(count));
                OodHead head(w);
                OodGradient grad(w);
                head.forward(xf.data());
                std::vector<OdinVersion> versions{OdinVersion::Ori, OdinVersion::H};
                if (kind.type != OodHeadType::Cls) versions.push_back(OdinVersion::G);
                for (OdinVersion v : versions) {
                    CAPTURE(ood_head_type_name(kind.type));
                    CAPTURE(kind.reduce);
                    CAPTURE(seed);
                    CAPTURE(isa_name(isa));
                    CAPTURE(name(v));
                    // The cls head's score is the maximum logit whatever the version.
                    const OdinVersion sv = kind.type == OodHeadType::Cls ? OdinVersion::H : v;
                    CHECK(odin_score(head, sv, nullptr) == doctest::Approx(ref.score(xd, v)).epsilon(1e-5));
                    std::vector<float> gr(count, NAN);
                    grad.input_gradient(head, v, gr.data());
                    const double step = 1e-6;
                    std::vector<double> xp = xd;
                    double scale = 0, err = 0;
                    for (size_t i = 0; i < count; ++i) {
                        xp[i] = xd[i] + step;
                        const double up = ref.score(xp, v);
                        xp[i] = xd[i] - step;
                        const double dn = ref.score(xp, v);
                        xp[i] = xd[i];
                        const double fd = -(up - dn) / (2 * step);
                        scale = std::max(scale, std::fabs(fd));
                        err = std::max(err, std::fabs(double(gr[i]) - fd));
                    }
                    INFO("max |grad - fd| " << err << " max |fd| " << scale);
                    CHECK(scale > 1e-4);
                    CHECK(err <= 1e-4 * scale);
                    worst = std::max(worst, err / scale);
                }
            }
        }
        std::printf("  %s head%s: worst max|grad - fd| / max|fd| %.3g\n", ood_head_type_name(kind.type),
                    kind.reduce ? "" : " without reduce (hs)", worst);
    }
}

TEST_CASE("OOD gradient splits the gradient between tied maxima as torch.amax") {
    SmallHead ref(5);
    // Two identical class rows give tied maxima of h and f whenever those classes lead.
    for (int j = 0; j < ref.m2; ++j) ref.h[size_t(ref.m2 + j)] = ref.h[size_t(j)];
    ref.hb[1] = ref.hb[0];
    for (int j = 0; j < ref.m2; ++j) ref.h[size_t(2 * ref.m2 + j)] = -std::fabs(ref.h[size_t(j)]) - 1.f;
    ref.hb[2] = -10.f;
    LayerStore store;
    const OodHeadWeights w = make_ood_head_weights(ref.params(), store);
    OodHead head(w);
    OodGradient grad(w);
    std::mt19937 rng(17);
    std::vector<float> x;
    for (int attempt = 0; attempt < 50; ++attempt) {
        x = random_vec(size_t(ref.n) * ref.n * ref.c, rng, -1.f, 1.f);
        head.forward(x.data());
        if (head.h()[0] == head.h()[1] && head.h()[0] > head.h()[2]) break;
    }
    REQUIRE(head.h()[0] == head.h()[1]);
    REQUIRE(head.h()[0] > head.h()[2]);
    // With the rows tied the score is the same function as with one of them, so the gradient is
    // the single-maximiser gradient (shared half and half between the two equal rows).
    SmallHead single = ref;
    for (int j = 0; j < ref.m2; ++j) single.h[size_t(ref.m2 + j)] = -std::fabs(ref.h[size_t(j)]) - 1.f;
    single.hb[1] = -10.f;
    LayerStore store1;
    const OodHeadWeights w1 = make_ood_head_weights(single.params(), store1);
    OodHead head1(w1);
    OodGradient grad1(w1);
    head1.forward(x.data());
    for (OdinVersion v : {OdinVersion::Ori, OdinVersion::H}) {
        std::vector<float> a(x.size()), b(x.size());
        grad.input_gradient(head, v, a.data());
        grad1.input_gradient(head1, v, b.data());
        CHECK(exot_test::max_abs_diff(a.data(), b.data(), a.size()) <= 1e-6 * exot_test::max_abs(b.data(), b.size()));
    }
}

TEST_CASE("OOD gradient refuses a head with other weights") {
    const SmallHead ref(3);
    LayerStore s1, s2;
    const OodHeadWeights w1 = make_ood_head_weights(ref.params(), s1);
    const OodHeadWeights w2 = make_ood_head_weights(ref.params(), s2);
    OodHead head(w2);
    OodGradient grad(w1);
    std::vector<float> x(size_t(ref.n) * ref.n * ref.c, 0.5f), g(x.size());
    head.forward(x.data());
    CHECK_THROWS_AS(grad.input_gradient(head, OdinVersion::Ori, g.data()), std::invalid_argument);
    OodHeadParams p = ref.params();
    p.fc2_weight = nullptr;
    CHECK_THROWS_AS(make_ood_head_weights(p, s1), std::invalid_argument);
    p = ref.params();
    p.bn1.scale.pop_back();
    CHECK_THROWS_AS(make_ood_head_weights(p, s1), std::invalid_argument);
}

TEST_CASE("odin_perturb: sign with +1 at zero, std division on channels 0..2 only") {
    const int pixels = 2, channels = 5;
    const float std_rgb[3] = {0.5f, 0.25f, 2.0f};
    const float x[10] = {1, 2, 3, 4, 5, -1, -2, -3, -4, -5};
    const float grad[10] = {0.f, -0.f, -1e-30f, 3.f, -2.f, -7.f, 1e-30f, 0.f, 0.f, -0.5f};
    // -0.f >= 0 holds, so both zeros give +1.
    const float sign_expect[10] = {2.f, 4.f, -0.5f, 1.f, -1.f, -2.f, 4.f, 0.5f, 1.f, -1.f};
    float xh[10], sg[10];
    const float eps = 0.125f;
    odin_perturb(x, grad, pixels, channels, std_rgb, eps, xh, sg);
    for (int i = 0; i < 10; ++i) {
        CAPTURE(i);
        CHECK(sg[i] == sign_expect[i]);
        CHECK(xh[i] == x[i] - eps * sign_expect[i]);
    }
    // No sign buffer, in place.
    float y[10];
    std::copy(x, x + 10, y);
    odin_perturb(y, grad, pixels, channels, std_rgb, eps, y, nullptr);
    for (int i = 0; i < 10; ++i) CHECK(y[i] == xh[i]);
    // Fewer than three channels: only those are divided.
    const float g2[2] = {1.f, -1.f}, x2[2] = {0.f, 0.f};
    float o2[2], s2[2];
    odin_perturb(x2, g2, 1, 2, std_rgb, 1.f, o2, s2);
    CHECK(s2[0] == 2.f);
    CHECK(s2[1] == -4.f);
    CHECK_THROWS_AS(odin_perturb(nullptr, g2, 1, 2, std_rgb, 1.f, o2, s2), std::invalid_argument);
}
