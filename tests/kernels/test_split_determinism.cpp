// The work split does not change results: GEMMs, direct convolutions (tap, generated-row and
// 1x1 paths) and Winograd convolutions give the same bits on 1 thread, on 2 threads, and on 2
// threads while a spinning thread competes for a core (so tasks land on threads in a
// different order each run). Each task writes disjoint outputs and no sum is split across
// tasks; this checks that it stays so.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstring>
#include <functional>
#include <thread>
#include <vector>

#include "engine/thread_pool.h"
#include "kernels/conv/conv2d.h"
#include "kernels/gemm/gemm.h"
#include "tests/support/kernel_checks.h"

using namespace exot;
using exot_test::random_vec;

namespace {

// Runs f into `out` on 1 thread, then 5 times on 2 threads and 5 times with a busy thread
// beside them, and checks every result is bit-identical to the first.
void check_split_independent(const std::function<void(std::vector<float>&)>& f, size_t n, const char* what) {
    std::vector<float> ref(n), got(n);
    set_num_threads(1);
    f(ref);
    set_num_threads(2);
    for (int busy = 0; busy < 2; ++busy) {
        std::atomic<bool> stop{false};
        std::thread spinner;
        if (busy)
            spinner = std::thread([&] {
                volatile uint64_t x = 0;
                while (!stop.load(std::memory_order_relaxed)) x = x + 1;
            });
        for (int rep = 0; rep < 5; ++rep) {
            std::fill(got.begin(), got.end(), -12345.f);
            f(got);
            INFO(what << (busy ? ", one core busy" : "") << ", run " << rep);
            CHECK(std::memcmp(ref.data(), got.data(), n * sizeof(float)) == 0);
        }
        stop = true;
        if (spinner.joinable()) spinner.join();
    }
}

}  // namespace

TEST_CASE("GEMMs give the same bits however their tasks are split") {
    exot_test::RestoreRuntime restore;
    for (const auto& mnk : std::vector<std::array<int64_t, 3>>{{528, 256, 256}, {400, 1024, 256}, {97, 70, 300}}) {
        const int64_t M = mnk[0], N = mnk[1], K = mnk[2];  // plain names: the lambdas below capture them
        const std::vector<float> a = random_vec(size_t(M * K), 1u), w = random_vec(size_t(N * K), 2u),
                                 bias = random_vec(size_t(N), 3u);
        const PackedMatrix B = pack_weights(w.data(), N, K, K);
        GemmEpilogue ep;
        ep.bias = bias.data();
        ep.relu = true;
        check_split_independent([&](std::vector<float>& c) { gemm_packed(M, a.data(), K, B, c.data(), N, ep); },
                                size_t(M * N), "gemm_packed");
    }
}

TEST_CASE("convolutions (direct paths and Winograd) give the same bits however their tasks are split") {
    exot_test::RestoreRuntime restore;
    struct C {
        Conv2dShape s;
        int H, W;
        bool winograd;
    };
    for (const C& c : std::vector<C>{{{128, 128, 3, 3, 1, 1}, 20, 20, false},   // taps
                                     {{64, 64, 3, 3, 1, 1}, 40, 40, false},     // generated rows
                                     {{256, 64, 1, 1, 1, 0}, 20, 20, false},    // 1x1
                                     {{64, 64, 3, 3, 1, 1}, 40, 40, true},      // Winograd F(4,3)
                                     {{256, 256, 3, 3, 1, 1}, 20, 20, true}}) {
        const Conv2dShape& s = c.s;
        const std::vector<float> w = random_vec(size_t(s.cout) * s.cin * s.kh * s.kw, 4u);
        const std::vector<float> in = random_vec(size_t(c.H) * c.W * s.cin, 5u);
        const std::vector<float> scale = random_vec(size_t(s.cout), 6u, 0.5f, 1.5f), shift = random_vec(size_t(s.cout), 7u);
        Conv2dLayer layer = make_conv2d_onednn_order(s, w.data(), nullptr, scale.data(), shift.data());
        if (c.winograd) REQUIRE(use_winograd(layer, 4));
        std::vector<float> scratch(std::max<size_t>(1, conv2d_scratch_floats(layer, c.H, c.W)));
        const int Ho = conv_out_size(c.H, s.kh, s.stride, s.pad), Wo = conv_out_size(c.W, s.kw, s.stride, s.pad);
        check_split_independent(
            [&](std::vector<float>& out) {
                conv2d_nhwc(layer, in.data(), c.H, c.W, out.data(), nullptr, true, scratch.data());
            },
            size_t(Ho) * Wo * s.cout, c.winograd ? "winograd conv" : "direct conv");
    }
}
