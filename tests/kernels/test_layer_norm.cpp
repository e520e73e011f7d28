#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/ops/layer_norm.h"
#include "tests/support/kernel_checks.h"

namespace {

using exot::Isa;
using namespace exot_test;

struct Case {
    int64_t rows, C;
    bool residual;
    float offset;   // added to every x: a large common mean stresses the variance computation
    float eps;
    double tol;     // on |out - ref|; outputs are O(|gamma| + |beta|) ~ 1
};

void check_case(const Case& c, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    const size_t n = size_t(c.rows * c.C);
    std::vector<float> x(n), res(n), gamma(size_t(c.C)), beta(size_t(c.C));
    for (auto& v : x) v = c.offset + 2.0f * u(rng);
    for (auto& v : res) v = u(rng);
    for (auto& v : gamma) v = 1.0f + 0.5f * u(rng);
    for (auto& v : beta) v = 0.5f * u(rng);
    const float* r = c.residual ? res.data() : nullptr;
    std::vector<float> ref(n);
    exot::layer_norm_reference(c.rows, c.C, x.data(), r, gamma.data(), beta.data(), c.eps, ref.data());

    RestoreRuntime restore;
    for (Isa isa : cpu_isas()) {
        REQUIRE(exot::set_isa_limit(isa));
        for (int threads : {1, 2}) {
            exot::set_num_threads(threads);
            INFO("isa=" << std::string(exot::isa_name(isa)) << " threads=" << threads << " rows=" << c.rows
                        << " C=" << c.C << " residual=" << c.residual << " offset=" << c.offset);
            std::vector<float> out(n + 1, 42.0f);
            exot::layer_norm(c.rows, c.C, x.data(), r, gamma.data(), beta.data(), c.eps, out.data());
            double worst = 0.0;
            for (size_t i = 0; i < n; ++i) worst = std::max(worst, double(std::fabs(out[i] - ref[i])));
            CHECK(worst <= c.tol);
            CHECK(out[n] == 42.0f);
            // In place over x gives the same result.
            std::vector<float> xi = x;
            exot::layer_norm(c.rows, c.C, xi.data(), r, gamma.data(), beta.data(), c.eps, xi.data());
            CHECK(std::equal(xi.begin(), xi.end(), out.begin()));
        }
    }
}

}  // namespace

TEST_CASE("layer_norm matches the double reference on odd shapes and every ISA") {
    const std::vector<Case> cases = {
        {528, 256, true, 0.0f, 1e-5f, 2e-6},   // the encoder's shape
        {528, 256, false, 0.0f, 1e-5f, 2e-6},
        {1, 1, false, 0.0f, 1e-5f, 0.0},       // a single value normalises to exactly beta
        {3, 5, true, 0.0f, 1e-5f, 2e-6},
        {13, 17, false, 0.0f, 1e-6f, 2e-6},
        {7, 33, true, 0.0f, 1e-5f, 2e-6},
        {4, 1000, false, 0.0f, 1e-5f, 3e-6},
        {300, 100, true, 0.0f, 1e-5f, 2e-6},    // threaded, rows not a multiple of anything
        {9, 256, false, 100.0f, 1e-5f, 2e-5},   // mean >> spread: a one-pass variance would fail
        {5, 31, true, -1000.0f, 1e-5f, 2e-4},
        {6, 64, false, 0.0f, 1.0f, 2e-6},       // eps comparable to the variance
    };
    uint32_t seed = 1;
    for (const Case& c : cases) check_case(c, seed++);
}

TEST_CASE("layer_norm of a constant row is beta; bad arguments throw") {
    RestoreRuntime restore;
    const int64_t C = 19;
    std::vector<float> x(C, 3.25f), gamma(C, 2.0f), beta(C), out(C);
    for (int64_t c = 0; c < C; ++c) beta[size_t(c)] = float(c) * 0.1f;
    for (Isa isa : cpu_isas()) {
        REQUIRE(exot::set_isa_limit(isa));
        exot::layer_norm(1, C, x.data(), nullptr, gamma.data(), beta.data(), 1e-5f, out.data());
        CHECK(out == beta);
    }
    CHECK_THROWS_AS(exot::layer_norm(-1, 4, x.data(), nullptr, gamma.data(), beta.data(), 1e-5f, out.data()),
                    std::invalid_argument);
    CHECK_THROWS_AS(exot::layer_norm(1, 4, x.data(), nullptr, nullptr, beta.data(), 1e-5f, out.data()),
                    std::invalid_argument);
    CHECK_THROWS_AS(exot::layer_norm(1, 4, x.data(), nullptr, gamma.data(), beta.data(), -1.0f, out.data()),
                    std::invalid_argument);
}
