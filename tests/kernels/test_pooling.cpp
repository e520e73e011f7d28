#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/ops/pooling.h"
#include "tests/support/kernel_checks.h"

using exot::Isa;
using namespace exot_test;

TEST_CASE("max pool output size follows PyTorch's floor rule") {
    CHECK(exot::max_pool2d_output_size(160, 3, 2, 1) == 80);
    CHECK(exot::max_pool2d_output_size(64, 3, 2, 1) == 32);
    CHECK(exot::max_pool2d_output_size(7, 3, 2, 1) == 4);
    CHECK(exot::max_pool2d_output_size(8, 2, 2, 0) == 4);
    CHECK(exot::max_pool2d_output_size(5, 2, 3, 1) == 2);
    CHECK(exot::max_pool2d_output_size(3, 3, 1, 0) == 1);
    CHECK_THROWS_AS(exot::max_pool2d_output_size(8, 3, 2, 2), std::invalid_argument);   // pad > k/2
    CHECK_THROWS_AS(exot::max_pool2d_output_size(2, 3, 1, 0), std::invalid_argument);
    CHECK_THROWS_AS(exot::max_pool2d_output_size(8, 0, 1, 0), std::invalid_argument);
    CHECK_THROWS_AS(exot::max_pool2d_output_size(8, 3, 0, 0), std::invalid_argument);
}

TEST_CASE("max_pool2d_nhwc equals the reference exactly on every ISA") {
    RestoreRuntime restore;
    struct Case {
        int H, W, C, k, stride, pad;
    };
    const std::vector<Case> cases = {
        {160, 160, 64, 3, 2, 1},   // the backbone's stem pool
        {64, 64, 64, 3, 2, 1},     // the template's
        {7, 9, 5, 3, 2, 1},   {5, 5, 17, 2, 1, 0}, {6, 7, 33, 3, 3, 1}, {1, 1, 3, 1, 1, 0},
        {9, 4, 70, 3, 2, 1},  {11, 13, 16, 5, 2, 2}, {4, 4, 1, 4, 1, 2},
    };
    for (const Case& c : cases) {
        // All-negative values: a padding of 0 instead of -inf would show at the borders.
        const std::vector<float> in = random_vec(size_t(c.H) * c.W * c.C, uint32_t(c.H * 31 + c.C), -10.0f, -1.0f);
        const int OH = exot::max_pool2d_output_size(c.H, c.k, c.stride, c.pad);
        const int OW = exot::max_pool2d_output_size(c.W, c.k, c.stride, c.pad);
        const size_t n = size_t(OH) * OW * c.C;
        std::vector<float> ref(n);
        exot::max_pool2d_nhwc_reference(in.data(), c.H, c.W, c.C, c.k, c.stride, c.pad, ref.data());
        for (Isa isa : cpu_isas()) {
            REQUIRE(exot::set_isa_limit(isa));
            for (int threads : {1, 2}) {
                exot::set_num_threads(threads);
                INFO("isa=" << std::string(exot::isa_name(isa)) << " threads=" << threads << " " << c.H << "x"
                            << c.W << "x" << c.C << " k=" << c.k << " s=" << c.stride << " p=" << c.pad);
                std::vector<float> out(n + 1, 42.0f);
                exot::max_pool2d_nhwc(in.data(), c.H, c.W, c.C, c.k, c.stride, c.pad, out.data());
                CHECK(out.back() == 42.0f);
                out.pop_back();
                CHECK(out == ref);
            }
        }
    }
}

TEST_CASE("global_avg_pool_nhwc matches the double reference on every ISA") {
    RestoreRuntime restore;
    struct Case {
        int H, W, C;
    };
    for (const Case& c : {Case{10, 10, 512}, Case{3, 5, 7}, Case{1, 1, 1}, Case{20, 20, 100}, Case{2, 3, 65}}) {
        const std::vector<float> in = random_vec(size_t(c.H) * c.W * c.C, uint32_t(c.C), -1.0f, 3.0f);
        std::vector<float> ref(size_t(c.C));
        exot::global_avg_pool_nhwc_reference(in.data(), c.H, c.W, c.C, ref.data());
        for (Isa isa : cpu_isas()) {
            REQUIRE(exot::set_isa_limit(isa));
            INFO("isa=" << std::string(exot::isa_name(isa)) << " " << c.H << "x" << c.W << "x" << c.C);
            std::vector<float> out(size_t(c.C) + 1, 42.0f);
            exot::global_avg_pool_nhwc(in.data(), c.H, c.W, c.C, out.data());
            CHECK(out.back() == 42.0f);
            double worst = 0;
            for (int i = 0; i < c.C; ++i) worst = std::max(worst, double(std::fabs(out[size_t(i)] - ref[size_t(i)])));
            // Float sums of H*W values in [-1, 3].
            CHECK(worst <= 3.0 * 1e-7 * std::sqrt(double(c.H * c.W)) + 1e-7);
        }
    }
    float v = 0;
    CHECK_THROWS_AS(exot::global_avg_pool_nhwc(&v, 0, 1, 1, &v), std::invalid_argument);
    CHECK_THROWS_AS(exot::max_pool2d_nhwc(&v, 1, 1, 1, 3, 1, 2, &v), std::invalid_argument);   // pad > k/2
    CHECK_THROWS_AS(exot::max_pool2d_nhwc(&v, 0, 1, 1, 1, 1, 0, &v), std::invalid_argument);
}
