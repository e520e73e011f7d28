#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/ops/soft_argmax.h"
#include "kernels/ops/softmax.h"
#include "tests/support/kernel_checks.h"

namespace {

using exot::Isa;
using namespace exot_test;

const float kInf = std::numeric_limits<float>::infinity();

// Largest |got - ref| / max(ref, 1e-30) over entries where ref > 1e-30, and the largest
// absolute error elsewhere.
void compare(const std::vector<float>& got, const std::vector<float>& ref, double* rel, double* abs_small) {
    *rel = 0.0;
    *abs_small = 0.0;
    for (size_t i = 0; i < ref.size(); ++i) {
        const double d = std::fabs(double(got[i]) - double(ref[i]));
        if (ref[i] > 1e-30f) *rel = std::max(*rel, d / double(ref[i]));
        else *abs_small = std::max(*abs_small, d);
    }
}

}  // namespace

TEST_CASE("softmax_rows matches the double reference on odd widths, masked entries and every ISA") {
    RestoreRuntime restore;
    struct Case {
        int64_t rows, n;
        float range, offset;
        bool with_neg_inf;
    };
    const std::vector<Case> cases = {
        {1, 1, 1, 0, false},   {3, 7, 3, 0, false},     {5, 400, 5, 0, true},  {64, 33, 10, 0, true},
        {2, 1000, 20, 0, false}, {4, 17, 2, 5000, false}, // large common offset: must be max-subtracted
        {600, 100, 8, -50, true},                         // threaded
        {3, 16, 80, 0, false},                            // very peaked rows, exps underflow to 0
    };
    uint32_t seed = 1;
    for (const Case& c : cases) {
        std::mt19937 rng(seed++);
        std::uniform_real_distribution<float> u(-c.range, c.range);
        std::bernoulli_distribution masked(0.3);
        std::vector<float> x(size_t(c.rows * c.n));
        for (int64_t r = 0; r < c.rows; ++r)
            for (int64_t i = 0; i < c.n; ++i)
                // Keep one finite entry per row so no row is all -inf.
                x[size_t(r * c.n + i)] = (c.with_neg_inf && i != r % c.n && masked(rng)) ? -kInf : c.offset + u(rng);
        std::vector<float> ref(x.size());
        exot::softmax_rows_reference(c.rows, c.n, x.data(), ref.data());
        for (Isa isa : cpu_isas()) {
            REQUIRE(exot::set_isa_limit(isa));
            for (int threads : {1, 2}) {
                exot::set_num_threads(threads);
                INFO("isa=" << std::string(exot::isa_name(isa)) << " threads=" << threads << " rows=" << c.rows
                            << " n=" << c.n << " offset=" << c.offset);
                std::vector<float> out(x.size() + 1, 42.0f);
                exot::softmax_rows(c.rows, c.n, x.data(), out.data());
                CHECK(out.back() == 42.0f);
                out.pop_back();
                double rel = 0, small = 0;
                compare(out, ref, &rel, &small);
                // float(x - max) is rounded: a relative error of ~6e-8 * |x - max| in each exp.
                CHECK(rel < 1e-6 + 2.4e-7 * c.range);
                CHECK(small < 1e-37);
                for (size_t i = 0; i < x.size(); ++i)
                    if (x[i] == -kInf) REQUIRE(out[i] == 0.0f);
                std::vector<float> inplace = x;
                exot::softmax_rows(c.rows, c.n, inplace.data(), inplace.data());
                CHECK(inplace == out);
            }
        }
    }
}

TEST_CASE("softmax_rows of an all -inf row is NaN, as in PyTorch") {
    RestoreRuntime restore;
    std::vector<float> x(2 * 21, -kInf);
    for (int i = 21; i < 42; ++i) x[size_t(i)] = float(i);
    for (Isa isa : cpu_isas()) {
        REQUIRE(exot::set_isa_limit(isa));
        std::vector<float> out(x.size());
        exot::softmax_rows(2, 21, x.data(), out.data());
        bool nan_row = true;
        for (int i = 0; i < 21; ++i) nan_row &= std::isnan(out[size_t(i)]);
        CHECK(nan_row);
        CHECK(std::isfinite(out[41]));
    }
    CHECK_THROWS_AS(exot::softmax_rows(-1, 2, x.data(), x.data()), std::invalid_argument);
}

TEST_CASE("soft_argmax matches the reference on the corner head's 20x20 map and odd maps") {
    RestoreRuntime restore;
    struct Case {
        int H, W;
        float cell, range;
    };
    for (const Case& c : {Case{20, 20, 16.0f, 8.0f}, Case{20, 20, 16.0f, 0.01f}, Case{7, 13, 2.5f, 3.0f},
                          Case{1, 1, 16.0f, 1.0f}, Case{5, 3, 1.0f, 30.0f}}) {
        std::mt19937 rng(c.H * 100 + c.W);
        std::uniform_real_distribution<float> u(-c.range, c.range);
        std::vector<float> s(size_t(c.H * c.W));
        for (auto& v : s) v = u(rng);
        float rx = 0, ry = 0;
        std::vector<float> rp(s.size());
        exot::soft_argmax_reference(s.data(), c.H, c.W, c.cell, &rx, &ry, rp.data());
        for (Isa isa : cpu_isas()) {
            REQUIRE(exot::set_isa_limit(isa));
            INFO("isa=" << std::string(exot::isa_name(isa)) << " H=" << c.H << " W=" << c.W << " range=" << c.range);
            float x = 0, y = 0, x2 = 0, y2 = 0;
            std::vector<float> p(s.size());
            exot::soft_argmax(s.data(), c.H, c.W, c.cell, &x, &y, p.data());
            exot::soft_argmax(s.data(), c.H, c.W, c.cell, &x2, &y2, nullptr);
            const double scale = double(c.cell) * std::max(c.H, c.W);
            CHECK(std::fabs(x - rx) <= 1e-6 * scale);
            CHECK(std::fabs(y - ry) <= 1e-6 * scale);
            CHECK(x2 == x);
            CHECK(y2 == y);
            double rel = 0, small = 0;
            compare(p, rp, &rel, &small);
            CHECK(rel < 1e-6 + 2.4e-7 * c.range);
        }
    }
    // A single dominant cell: the expectation is that cell's coordinates.
    std::vector<float> s(20 * 20, 0.0f);
    s[size_t(7 * 20 + 13)] = 200.0f;
    float x = 0, y = 0;
    exot::soft_argmax(s.data(), 20, 20, 16.0f, &x, &y, nullptr);
    CHECK(x == doctest::Approx(13 * 16.0).epsilon(1e-6));
    CHECK(y == doctest::Approx(7 * 16.0).epsilon(1e-6));
    CHECK_THROWS_AS(exot::soft_argmax(s.data(), 0, 20, 16.0f, &x, &y, nullptr), std::invalid_argument);
}
