// The arithmetic that reproduces PyTorch's rounding: the GEMM's fixed K blocks and late
// epilogue (GemmEpilogue::k_block, k_first, post_scale, residual_after_sum), the channel-blocked
// im2col order, make_conv2d_onednn_order and oneDNN's 1x1 reduce blocking. Each result is
// compared exactly with a plain loop doing the documented operations in the documented order
// (std::fma chains where the kernels use FMA), and loosely with a double-precision reference.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/conv/conv2d.h"
#include "kernels/gemm/gemm.h"
#include "kernels/conv/im2col.h"
#include "tests/support/kernel_checks.h"

using namespace exot;
using namespace exot_test;

namespace {

// One multiply-accumulate as the active ISA's GEMM kernel does it: fused on AVX2 / AVX-512,
// a rounded product then a rounded sum in the portable kernel.
float mac(float a, float b, float acc, bool fused) {
    if (fused) return std::fma(a, b, acc);
    const float p = a * b;
    return acc + p;
}

int64_t count_mismatches(const std::vector<float>& a, const std::vector<float>& b) {
    int64_t n = 0;
    for (size_t i = 0; i < a.size(); ++i) n += a[i] != b[i];
    return n;
}

}  // namespace

TEST_CASE("gemm with fixed K blocks: each block summed in order from zero, then added to the total") {
    IsaGuard guard;
    set_num_threads(2);
    for (Isa isa : cpu_isas()) {
        REQUIRE(set_isa_limit(isa));
        const bool fused = isa != Isa::Scalar;
        // M values leave tiles of 1..3 rows, which the AVX-512 kernel would otherwise split.
        for (int64_t M : {1, 2, 3, 17, 31, 45})
            for (int64_t N : {1, 19, 40})
                for (int64_t K : {1, 37, 100})
                    for (int64_t kb : {int64_t(1), int64_t(16), int64_t(33), K})
                        for (int variant = 0; variant < 6; ++variant) {
                            // residual: with the first block (0), after post_scale (1), after the sum (2)
                            const bool with_bias = variant & 1, post = variant / 2 == 1, after = variant / 2 == 2;
                            const int64_t kf = variant == 3 && kb + 1 <= K ? kb + 1 : 0;
                            const std::vector<float> A = random_vec(size_t(M * K), 1), Bw = random_vec(size_t(N * K), 2);
                            const std::vector<float> bias = random_vec(size_t(N), 3), res = random_vec(size_t(M * N), 4);
                            const std::vector<float> sc = random_vec(size_t(N), 5, 0.5f, 2.f), sh = random_vec(size_t(N), 6);
                            const PackedMatrix B = pack_weights(Bw.data(), N, K, K);
                            GemmEpilogue ep;
                            ep.k_block = kb;
                            ep.k_first = kf;
                            ep.bias = with_bias ? bias.data() : nullptr;
                            ep.residual = res.data();
                            ep.ldr = N;
                            ep.relu = true;
                            if (post) {
                                ep.post_scale = sc.data();
                                ep.post_shift = sh.data();
                            }
                            ep.residual_after_sum = after;
                            std::vector<float> C(size_t(M * N), NAN), want(size_t(M * N));
                            gemm_packed(M, A.data(), K, B, C.data(), N, ep);
                            for (int64_t m = 0; m < M; ++m)
                                for (int64_t n = 0; n < N; ++n) {
                                    float total = 0.f;
                                    for (int64_t k0 = 0, b = 0; k0 < K; ++b) {
                                        const int64_t len = std::min(K - k0, b == 0 && kf > 0 ? kf : kb);
                                        float acc = 0.f;
                                        for (int64_t k = k0; k < k0 + len; ++k)
                                            acc = mac(A[size_t(m * K + k)], Bw[size_t(n * K + k)], acc, fused);
                                        if (b == 0) {
                                            total = acc;
                                            if (with_bias) total = total + bias[size_t(n)];
                                            if (!post && !after) total = total + res[size_t(m * N + n)];
                                        } else {
                                            total = acc + total;
                                        }
                                        k0 += len;
                                    }
                                    if (post) {
                                        total = total * sc[size_t(n)];
                                        total = total + sh[size_t(n)];
                                    }
                                    if (post || after) total = total + res[size_t(m * N + n)];
                                    want[size_t(m * N + n)] = total > 0.f ? total : 0.f;
                                }
                            INFO(isa_name(isa) << " M " << M << " N " << N << " K " << K << " k_block " << kb
                                               << " k_first " << kf << " bias " << with_bias << " post " << post
                                               << " residual after the sum " << after);
                            CHECK(count_mismatches(C, want) == 0);
                        }
    }
}

TEST_CASE("gemm rejects a lone post_scale, and the residual in C when it comes after a sum of several blocks") {
    const std::vector<float> A(4, 1.f), Bw(4, 1.f), sc(2, 1.f);
    std::vector<float> C(4);
    const PackedMatrix B = pack_weights(Bw.data(), 2, 2, 2);
    GemmEpilogue ep;
    ep.post_scale = sc.data();
    CHECK_THROWS_AS(gemm_packed(2, A.data(), 2, B, C.data(), 2, ep), std::invalid_argument);

    // K = 300 is summed in several blocks (chosen, or fixed at 128): the residual would be
    // overwritten by the first block's partial sum before the last block reads it.
    const int64_t M = 5, N = 3, K = 300;
    const std::vector<float> A2 = random_vec(size_t(M * K), 21), W2 = random_vec(size_t(N * K), 22);
    const std::vector<float> scale = random_vec(size_t(N), 23, 0.5f, 2.f), shift = random_vec(size_t(N), 24);
    const PackedMatrix B2 = pack_weights(W2.data(), N, K, K);
    std::vector<float> R = random_vec(size_t(M * N), 25);
    GemmEpilogue post;
    post.post_scale = scale.data();
    post.post_shift = shift.data();
    post.residual = R.data();
    post.ldr = N;
    CHECK_FALSE(gemm_residual_may_be_output(B2, post, N));
    CHECK_THROWS_AS(gemm_packed(M, A2.data(), K, B2, R.data(), N, post), std::invalid_argument);
    post.k_block = 128;
    CHECK_THROWS_AS(gemm_packed(M, A2.data(), K, B2, R.data(), N, post), std::invalid_argument);
    GemmEpilogue after;
    after.residual = R.data();
    after.ldr = N;
    after.residual_after_sum = true;
    CHECK_THROWS_AS(gemm_packed(M, A2.data(), K, B2, R.data(), N, after), std::invalid_argument);
    // A different row stride never aliases safely.
    GemmEpilogue plain;
    plain.residual = R.data();
    plain.ldr = N + 1;
    CHECK_FALSE(gemm_residual_may_be_output(B2, plain, N));

    // In one block (k_block >= K) the update in place equals the out-of-place result bit for bit.
    for (bool relu : {false, true}) {
        post.k_block = 512;
        post.relu = relu;
        CHECK(gemm_residual_may_be_output(B2, post, N));
        std::vector<float> out(size_t(M * N));
        gemm_packed(M, A2.data(), K, B2, out.data(), N, post);
        std::vector<float> in_place = R;
        GemmEpilogue same = post;
        same.residual = in_place.data();
        gemm_packed(M, A2.data(), K, B2, in_place.data(), N, same);
        CHECK(count_mismatches(in_place, out) == 0);
    }
}

TEST_CASE("im2col in the channel-blocked order") {
    IsaGuard guard;
    set_num_threads(2);
    for (int stride : {1, 2})
        for (int pad : {0, 1}) {
            const int H = 7, W = 6, cin = 12, cb = 4, k = 3;
            const Im2colGeometry g{H, W, cin, k, k, stride, pad, conv_out_size(H, k, stride, pad),
                                   conv_out_size(W, k, stride, pad), cb};
            const std::vector<float> in = random_vec(size_t(H * W * cin), 7);
            std::vector<float> cols(size_t(g.Ho * g.Wo * g.cols()), NAN);
            im2col_nhwc(g, in.data(), cols.data());
            int64_t bad = 0;
            for (int oy = 0; oy < g.Ho; ++oy)
                for (int ox = 0; ox < g.Wo; ++ox)
                    for (int ci = 0; ci < cin; ++ci)
                        for (int ky = 0; ky < k; ++ky)
                            for (int kx = 0; kx < k; ++kx) {
                                const int iy = oy * stride - pad + ky, ix = ox * stride - pad + kx;
                                const float v = iy < 0 || iy >= H || ix < 0 || ix >= W ? 0.f : in[size_t((iy * W + ix) * cin + ci)];
                                const int64_t col = ((int64_t(ci / cb) * k + ky) * k + kx) * cb + ci % cb;
                                bad += cols[size_t((oy * g.Wo + ox) * g.cols() + col)] != v;
                            }
            INFO("stride " << stride << " pad " << pad);
            CHECK(bad == 0);
        }
    const Im2colGeometry odd{5, 5, 12, 3, 3, 1, 1, 5, 5, 5};   // 5 does not divide 12
    std::vector<float> in(5 * 5 * 12), cols(size_t(25 * odd.cols()));
    CHECK_THROWS_AS(im2col_nhwc(odd, in.data(), cols.data()), std::invalid_argument);
    CHECK_THROWS_AS(col2im_nhwc(Im2colGeometry{5, 5, 12, 3, 3, 1, 1, 5, 5, 4}, cols.data(), in.data()),
                    std::invalid_argument);
}

namespace {

struct OrderCase {
    int cin, cout, k, stride, pad, H, W;
    bool bias, bn, residual, relu;
};

// make_conv2d_onednn_order's documented arithmetic, as plain loops.
std::vector<float> emulate_onednn_order(const OrderCase& c, const std::vector<float>& w, const float* bias,
                                        const float* scale, const float* shift, const std::vector<float>& in,
                                        const float* residual, bool fused) {
    const int Ho = conv_out_size(c.H, c.k, c.stride, c.pad), Wo = conv_out_size(c.W, c.k, c.stride, c.pad);
    const bool pointwise = c.k == 1 && c.pad == 0;
    const int cb = !pointwise && c.cin % 16 == 0 ? 16 : c.cin;
    const int kb_1x1 = pointwise ? onednn_1x1_k_block(c.cin, c.cout, Ho, Wo) : 0;
    std::vector<float> out(size_t(Ho * Wo * c.cout));
    for (int oy = 0; oy < Ho; ++oy)
        for (int ox = 0; ox < Wo; ++ox)
            for (int o = 0; o < c.cout; ++o) {
                auto term = [&](int ci, int ky, int kx, float acc) {
                    const int iy = oy * c.stride - c.pad + ky, ix = ox * c.stride - c.pad + kx;
                    if (iy < 0 || iy >= c.H || ix < 0 || ix >= c.W) return acc;
                    return mac(in[size_t((iy * c.W + ix) * c.cin + ci)],
                               w[size_t(((o * c.cin + ci) * c.k + ky) * c.k + kx)], acc, fused);
                };
                float total = 0.f;
                if (pointwise) {
                    for (int c0 = 0; c0 < c.cin; c0 += kb_1x1) {
                        float acc = c0 == 0 && bias ? bias[o] : 0.f;   // the bias starts the sum
                        for (int ci = c0; ci < std::min(c.cin, c0 + kb_1x1); ++ci) acc = term(ci, 0, 0, acc);
                        total = c0 == 0 ? acc : acc + total;
                    }
                } else {
                    for (int c0 = 0; c0 < c.cin; c0 += cb) {
                        float acc = 0.f;
                        for (int ky = 0; ky < c.k; ++ky)
                            for (int kx = 0; kx < c.k; ++kx)
                                for (int ci = c0; ci < c0 + cb; ++ci) acc = term(ci, ky, kx, acc);
                        if (c0 == 0) total = bias ? acc + bias[o] : acc;
                        else total = acc + total;
                    }
                }
                if (scale) {
                    total = total * scale[o];
                    total = total + shift[o];
                }
                const size_t i = size_t((oy * Wo + ox) * c.cout + o);
                if (residual) total = total + residual[i];
                out[i] = c.relu && !(total > 0.f) ? 0.f : total;
            }
    return out;
}

}  // namespace

TEST_CASE("make_conv2d_onednn_order: the documented order exactly, and close to the double reference") {
    IsaGuard guard;
    set_num_threads(2);
    const OrderCase cases[] = {
        {32, 20, 3, 1, 1, 9, 7, false, true, true, true},     // two 16-channel blocks, padded border
        {48, 33, 3, 2, 1, 11, 10, true, true, false, true},   // stride 2, conv bias after the first block
        {3, 17, 7, 2, 3, 19, 17, false, true, false, true},   // the stem: one sequential sum
        {20, 9, 3, 1, 1, 6, 6, false, true, true, false},     // cin not a multiple of 16: one block
        {160, 18, 3, 1, 1, 5, 6, false, true, true, true},    // K = 1440: read per tap from the padded input
        {128, 40, 3, 2, 1, 17, 16, false, true, true, true},  // taps, stride 2, rows of 8 in two tiles
        {256, 33, 3, 1, 1, 4, 30, true, true, false, true},   // taps, 30-pixel rows in equal tiles
        {112, 24, 3, 1, 1, 9, 7, false, true, true, true},    // 112 channels: generated rows
        {176, 24, 1, 1, 0, 12, 12, false, true, true, true},  // 1x1, blocks of 80, 80, 16
        {176, 24, 1, 1, 0, 12, 12, true, false, false, false},   // 1x1 with bias: bias starts the sum
        {48, 40, 1, 2, 0, 13, 11, true, true, false, false},  // strided 1x1 with bias and batch norm
    };
    for (Isa isa : cpu_isas()) {
        REQUIRE(set_isa_limit(isa));
        for (const OrderCase& c : cases) {
            const Conv2dShape s{c.cin, c.cout, c.k, c.k, c.stride, c.pad};
            const int Ho = conv_out_size(c.H, c.k, c.stride, c.pad), Wo = conv_out_size(c.W, c.k, c.stride, c.pad);
            const std::vector<float> w = random_vec(size_t(c.cout * c.cin * c.k * c.k), 11);
            const std::vector<float> in = random_vec(size_t(c.H * c.W * c.cin), 12, -1.f, 2.f);
            const std::vector<float> bias = random_vec(size_t(c.cout), 13), scale = random_vec(size_t(c.cout), 14, 0.3f, 3.f);
            const std::vector<float> shift = random_vec(size_t(c.cout), 15), res = random_vec(size_t(Ho * Wo * c.cout), 16);
            const float* b = c.bias ? bias.data() : nullptr;
            const float* sc = c.bn ? scale.data() : nullptr;
            const float* sh = c.bn ? shift.data() : nullptr;
            const float* r = c.residual ? res.data() : nullptr;
            const Conv2dLayer layer = make_conv2d_onednn_order(s, w.data(), b, sc, sh);
            std::vector<float> scratch(conv2d_scratch_floats(layer, c.H, c.W) + 1);
            std::vector<float> out(size_t(Ho * Wo * c.cout), NAN);
            conv2d_nhwc(layer, in.data(), c.H, c.W, out.data(), r, c.relu, scratch.data());

            const std::vector<float> want = emulate_onednn_order(c, w, b, sc, sh, in, r, isa != Isa::Scalar);
            INFO(isa_name(isa) << " " << c.k << "x" << c.k << "/s" << c.stride << " " << c.cin << "->" << c.cout << " on "
                               << c.H << "x" << c.W << " bias " << c.bias << " bn " << c.bn << " residual " << c.residual);
            CHECK(count_mismatches(out, want) == 0);

            // Against double precision: the rounding differs, the value must not.
            std::vector<float> ref(out.size());
            conv2d_reference_nhwc(s, w.data(), b, in.data(), c.H, c.W, ref.data());
            for (size_t i = 0; i < ref.size(); ++i) {
                const int o = int(i % size_t(c.cout));
                double v = ref[i];
                if (sc) v = v * sc[o] + sh[o];
                if (r) v += r[i];
                ref[i] = float(c.relu && v < 0 ? 0.0 : v);
            }
            const double scale_ref = std::max(1.0, exot_test::max_abs(ref.data(), ref.size()));
            CHECK(exot_test::max_abs_diff(out.data(), ref.data(), ref.size()) <=
                  1e-5 * std::sqrt(double(c.cin * c.k * c.k)) * scale_ref);
        }
    }
}

TEST_CASE("oneDNN's 1x1 reduce blocking for the shapes measured against PyTorch") {
    // (cin, cout, Ho, Wo) -> channels per block, as found bit-exact against torch 1.13 / oneDNN 2.6
    // on the search (320) and template (128) backbones of the fixtures.
    struct Row {
        int cin, cout, Ho, Wo, block;
    };
    const Row rows[] = {
        {1024, 256, 20, 20, 80},  {256, 1024, 20, 20, 256}, {512, 1024, 20, 20, 512}, {512, 128, 40, 40, 512},
        {512, 256, 40, 40, 512},  {256, 64, 80, 80, 256},   {64, 256, 80, 80, 64},    {256, 64, 32, 32, 112},
        {256, 128, 32, 32, 112},  {64, 64, 32, 32, 64},     {512, 128, 16, 16, 80},   {512, 256, 16, 16, 80},
        {1024, 256, 8, 8, 256},   {512, 1024, 8, 8, 256},   {256, 512, 16, 16, 256},
    };
    for (const Row& r : rows) {
        INFO(r.cin << "->" << r.cout << " at " << r.Ho << "x" << r.Wo);
        CHECK(onednn_1x1_k_block(r.cin, r.cout, r.Ho, r.Wo) == r.block);
    }
    CHECK_THROWS_AS(onednn_1x1_k_block(0, 1, 1, 1), std::invalid_argument);
}
