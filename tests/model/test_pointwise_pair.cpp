// The fused pair of 1x1 int8 convolutions (tracker/model/graph_ops.h, add_pointwise_pair): the
// same bytes as the two convolutions as separate nodes, at every int8 kernel level and 1 and 2
// threads, on map sizes that leave a partial block of pixels; and when the pair is not fused.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <vector>

#include "engine/cpu_features.h"
#include "engine/graph.h"
#include "engine/thread_pool.h"
#include "kernels/conv/conv2d.h"
#include "kernels/conv/conv2d_int8.h"
#include "kernels/conv/gemm_kernel_set.h"
#include "tests/support/kernel_checks.h"
#include "tracker/model/graph_ops.h"

namespace {

using exot::Isa;
using namespace exot_test;

struct Outputs {
    std::vector<float> a, b;
};

// relu(conv_a(x) + residual) and relu(conv_b(that)), through one graph.
Outputs run(const exot::Conv2dLayer& ca, const exot::Conv2dLayer& cb, int H, int W, const std::vector<float>& x,
            const std::vector<float>& residual, bool fused) {
    exot::Graph g;
    std::vector<float> xin = x;
    Outputs o;
    o.a.assign(size_t(H) * W * ca.s.cout, 0.f);
    o.b.assign(size_t(H) * W * cb.s.cout, 0.f);
    const exot::FeatureMap in{g.external("x", exot::Shape{H, W, ca.s.cin}, xin.data()), H, W, ca.s.cin};
    const exot::ValueId res = g.value("residual", exot::Shape{H, W, ca.s.cout});
    g.add_node("residual", "copy", {}, {res}, 0, [&, res] { std::copy(residual.begin(), residual.end(), g.data(res)); });
    exot::FeatureMap a, b;
    const exot::GemmKernelSet& k = exot::our_gemm_kernels();
    if (fused) {
        REQUIRE(exot::pointwise_pair_fusable(k, ca, cb, in));
        const exot::FeatureMapPair p = exot::add_pointwise_pair(g, "blk0.conv3", ca, in, res, "blk1.conv1", cb);
        a = p.a;
        b = p.b;
    } else {
        a = exot::add_conv(g, k, "blk0.conv3", ca, in, true, res);
        b = exot::add_conv(g, k, "blk1.conv1", cb, a, true);
    }
    g.keep(a.id);
    g.keep(b.id);
    g.add_node("out", "copy", {a.id, b.id}, {}, 0, [&, a, b] {
        std::copy(g.data(a.id), g.data(a.id) + o.a.size(), o.a.begin());
        std::copy(g.data(b.id), g.data(b.id) + o.b.size(), o.b.begin());
    });
    g.plan();
    g.run();
    return o;
}

}  // namespace

TEST_CASE("fused 1x1 int8 pair: the same bytes as two convolution nodes, every level, 1 and 2 threads") {
    RestoreRuntime restore;
    std::vector<Isa> levels{Isa::Scalar};
    if (exot::isa_supported(Isa::Avx2)) levels.push_back(Isa::Avx2);
    if (exot::isa_supported(Isa::AvxVnni)) levels.push_back(Isa::AvxVnni);
    if (exot::isa_supported(Isa::Avx512) && exot::cpu_features().avx512_vnni) levels.push_back(Isa::Avx512);
    struct Case {
        int H, W, c_mid, c_out, c_next;
    };
    // Blocks of 126 pixels at 256 channels and of 28 at 1024: the first two maps end in a partial block.
    for (const Case& c : {Case{40, 41, 16, 256, 32}, Case{12, 61, 8, 1024, 16}, Case{5, 7, 32, 256, 64}, Case{1, 1, 8, 16, 8}}) {
        const std::vector<float> wa = random_vec(size_t(c.c_out) * c.c_mid, 1, -0.3f, 0.3f);
        const std::vector<float> wb = random_vec(size_t(c.c_next) * c.c_out, 2, -0.3f, 0.3f);
        const std::vector<float> ba = random_vec(size_t(c.c_out), 3, -0.2f, 0.2f);
        const std::vector<float> bb = random_vec(size_t(c.c_next), 4, -0.2f, 0.2f);
        const std::vector<float> x = random_vec(size_t(c.H) * c.W * c.c_mid, 5, 0.f, 2.f);
        const std::vector<float> residual = random_vec(size_t(c.H) * c.W * c.c_out, 6, -1.f, 1.f);
        for (Isa level : levels) {
            REQUIRE(exot::set_isa_limit(level));
            exot::Conv2dLayer ca = exot::make_conv2d({c.c_mid, c.c_out, 1, 1, 1, 0}, wa.data(), ba.data(), nullptr, nullptr);
            exot::Conv2dLayer cb = exot::make_conv2d({c.c_out, c.c_next, 1, 1, 1, 0}, wb.data(), bb.data(), nullptr, nullptr);
            CHECK_FALSE(exot::pointwise_pair_fusable(exot::our_gemm_kernels(), ca, cb, {0, c.H, c.W, c.c_mid}));  // fp32
            exot::convert_to_int8(ca);
            exot::convert_to_int8(cb);
            for (int threads : {1, 2}) {
                exot::set_num_threads(threads);
                const Outputs two = run(ca, cb, c.H, c.W, x, residual, false);
                const Outputs one = run(ca, cb, c.H, c.W, x, residual, true);
                INFO("level " << exot::isa_name(level) << " threads " << threads << " map " << c.H << "x" << c.W);
                CHECK(one.a == two.a);
                CHECK(one.b == two.b);
                CHECK(max_abs(two.b.data(), two.b.size()) > 0.0);
            }
        }
    }
}
