// The fused int8 encoder tail (tracker/model/transformer.h, add_encoder_tail_int8): the same
// bytes as out_proj, norm1, linear1, linear2 and norm2 as separate nodes, at every int8 kernel
// level and 1 and 2 threads, with a partial block of rows.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <vector>

#include "engine/cpu_features.h"
#include "engine/graph.h"
#include "engine/thread_pool.h"
#include "kernels/conv/conv2d.h"
#include "kernels/gemm/gemm_int8.h"
#include "tests/support/kernel_checks.h"
#include "tracker/model/graph_ops.h"
#include "tracker/model/transformer.h"

namespace {

using exot::Isa;
using namespace exot_test;

std::vector<float> run(const exot::EncoderLayer& e, int64_t L, int64_t d, const std::vector<float>& att,
                       const std::vector<float>& src, bool fused) {
    exot::Graph g;
    std::vector<float> a = att, s = src, out(size_t(L * d), 0.f);
    const exot::ValueId av = g.external("att", exot::Shape{L, d}, a.data());
    const exot::ValueId sv = g.external("src", exot::Shape{L, d}, s.data());
    const exot::ValueId ov = g.external("out", exot::Shape{L, d}, out.data());
    exot::ValueId r;
    if (fused) {
        r = exot::add_encoder_tail_int8(g, "enc.tail", e, av, sv, L);
    } else {
        const exot::GemmKernelSet& k = exot::our_gemm_kernels();
        const exot::ValueId res1 = exot::add_linear(g, k, "enc.out_proj", *e.attn.out, e.attn.out_bias, av, L, -1, 0, false, sv);
        const exot::ValueId x1 = exot::add_layer_norm(g, "enc.norm1", res1, e.norm1.gamma, e.norm1.beta);
        const exot::ValueId h = exot::add_linear(g, k, "enc.linear1", *e.ffn.w1, e.ffn.b1, x1, L, -1, 0, true);
        const exot::ValueId res2 = exot::add_linear(g, k, "enc.linear2", *e.ffn.w2, e.ffn.b2, h, L, -1, 0, false, x1);
        r = exot::add_layer_norm(g, "enc.norm2", res2, e.norm2.gamma, e.norm2.beta);
    }
    g.add_node("copy", "copy", {r}, {ov}, 0, [&g, r, ov, L, d] {
        std::copy(g.data(r), g.data(r) + L * d, g.data(ov));
    });
    g.plan();
    g.run();
    return out;
}

}  // namespace

TEST_CASE("fused int8 encoder tail: the same bytes as the separate nodes, every level, 1 and 2 threads") {
    RestoreRuntime restore;
    std::vector<Isa> levels{Isa::Scalar};
    if (exot::isa_supported(Isa::Avx2)) levels.push_back(Isa::Avx2);
    if (exot::isa_supported(Isa::AvxVnni)) levels.push_back(Isa::AvxVnni);
    if (exot::isa_supported(Isa::Avx512) && exot::cpu_features().avx512_vnni) levels.push_back(Isa::Avx512);
    const int64_t L = 130, d = 48, ff = 96;   // 56-row blocks: the last one 18 rows
    const std::vector<float> wo = random_vec(size_t(d * d), 1, -0.2f, 0.2f), bo = random_vec(size_t(d), 2, -0.1f, 0.1f);
    const std::vector<float> w1 = random_vec(size_t(ff * d), 3, -0.2f, 0.2f), b1 = random_vec(size_t(ff), 4, -0.1f, 0.1f);
    const std::vector<float> w2 = random_vec(size_t(d * ff), 5, -0.2f, 0.2f), b2 = random_vec(size_t(d), 6, -0.1f, 0.1f);
    const std::vector<float> g1 = random_vec(size_t(d), 7, 0.5f, 1.5f), be1 = random_vec(size_t(d), 8, -0.2f, 0.2f);
    const std::vector<float> g2 = random_vec(size_t(d), 9, 0.5f, 1.5f), be2 = random_vec(size_t(d), 10, -0.2f, 0.2f);
    const std::vector<float> att = random_vec(size_t(L * d), 11, -1.f, 1.f), src = random_vec(size_t(L * d), 12, -1.f, 1.f);
    for (Isa level : levels) {
        REQUIRE(exot::set_isa_limit(level));
        const exot::PackedMatrix Wo = exot::pack_weights_int8(wo.data(), d, d, d);
        const exot::PackedMatrix W1 = exot::pack_weights_int8(w1.data(), ff, d, d);
        const exot::PackedMatrix W2 = exot::pack_weights_int8(w2.data(), d, ff, ff);
        exot::EncoderLayer e;
        e.attn.out = &Wo;
        e.attn.out_bias = bo.data();
        e.ffn = {&W1, b1.data(), &W2, b2.data()};
        e.norm1 = {g1.data(), be1.data()};
        e.norm2 = {g2.data(), be2.data()};
        for (int threads : {1, 2}) {
            exot::set_num_threads(threads);
            const std::vector<float> separate = run(e, L, d, att, src, false);
            const std::vector<float> fused = run(e, L, d, att, src, true);
            INFO("level " << exot::isa_name(level) << " threads " << threads);
            CHECK(fused == separate);
            CHECK(max_abs(separate.data(), separate.size()) > 0.1);
        }
    }
}
