#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/ops/elementwise.h"
#include "tests/support/kernel_checks.h"

namespace {

using exot::Isa;
using namespace exot_test;

// Distance in units of the last place of the float nearest to `exact` (denormal spacing below
// the normal range).
double ulp_error(float got, double exact) {
    if (std::isinf(exact) || exact > double(std::numeric_limits<float>::max())) return std::isinf(got) ? 0.0 : 1e30;
    const float ef = float(exact);
    int e = 0;
    std::frexp(double(ef) == 0.0 ? std::numeric_limits<float>::min() : double(ef), &e);
    const double ulp = std::ldexp(1.0, std::max(e - 24, -149));
    return std::fabs(double(got) - exact) / ulp;
}

float from_bits(uint32_t b) {
    float f;
    std::memcpy(&f, &b, 4);
    return f;
}

// Odd lengths around the vector widths, and one long enough to be split over two threads.
const int64_t kLengths[] = {0, 1, 7, 8, 9, 15, 16, 17, 31, 33, 100, 1000, 200003};

}  // namespace

TEST_CASE("vectorised exp is within 2 ulp of exp over the whole float range, on every ISA") {
    RestoreRuntime restore;
    // Every 211th float bit pattern from -104 to +89 (where exp goes from 0 through the denormals
    // to overflow), both signs.
    std::vector<float> x;
    for (uint32_t b = 0; b < 0x7f800000u; b += 211) {
        const float f = from_bits(b);
        if (f <= 89.0f) x.push_back(f);
        if (f <= 104.0f) x.push_back(-f);
    }
    // Edges: overflow threshold, denormal and underflow boundaries, specials.
    for (float f : {88.7228391f, 88.7228394f, 88.72f, -87.3365479f, -87.34f, -103.2789f, -103.972f, -104.0f,
                    -150.0f, 0.0f, -0.0f, 1e-30f, -1e-30f, 0.5f, -0.5f, 1.0f, -1.0f})
        x.push_back(f);
    const float inf = std::numeric_limits<float>::infinity();
    x.push_back(inf);
    x.push_back(-inf);
    x.push_back(std::numeric_limits<float>::quiet_NaN());
    const size_t n = x.size();
    REQUIRE(n > 1000000);

    for (Isa isa : cpu_isas()) {
        REQUIRE(exot::set_isa_limit(isa));
        std::vector<float> y(n);
        exot::exponential(x.data(), y.data(), int64_t(n));
        double worst = 0.0;
        float worst_x = 0.0f;
        size_t bad_specials = 0;
        for (size_t i = 0; i < n; ++i) {
            if (std::isnan(x[i])) {
                bad_specials += !std::isnan(y[i]);
                continue;
            }
            if (x[i] == -inf) {
                bad_specials += y[i] != 0.0f;
                continue;
            }
            const double err = ulp_error(y[i], std::exp(double(x[i])));
            if (err > worst) {
                worst = err;
                worst_x = x[i];
            }
        }
        INFO("isa=" << std::string(exot::isa_name(isa)) << " worst at x=" << worst_x);
        MESSAGE("exp on " << std::string(exot::isa_name(isa)) << ": worst " << worst << " ulp at x=" << worst_x);
        CHECK(worst <= 2.0);
        CHECK(bad_specials == 0);
        // In place gives the same values.
        std::vector<float> z = x;
        exot::exponential(z.data(), z.data(), int64_t(n));
        CHECK(std::memcmp(z.data(), y.data(), n * sizeof(float)) == 0);
    }
}

TEST_CASE("add, relu and scale_rows are exact on every ISA, including in place and threaded") {
    RestoreRuntime restore;
    for (Isa isa : cpu_isas()) {
        REQUIRE(exot::set_isa_limit(isa));
        for (int threads : {1, 2}) {
            exot::set_num_threads(threads);
            for (int64_t n : kLengths) {
                INFO("isa=" << std::string(exot::isa_name(isa)) << " threads=" << threads << " n=" << n);
                const std::vector<float> a = random_vec(size_t(n), 1, -3, 3), b = random_vec(size_t(n), 2, -3, 3);
                // One float past the end must stay untouched.
                std::vector<float> out(size_t(n) + 1, 42.0f);
                exot::add(a.data(), b.data(), out.data(), n);
                bool ok = out[size_t(n)] == 42.0f;
                for (int64_t i = 0; i < n; ++i) ok &= out[size_t(i)] == a[size_t(i)] + b[size_t(i)];
                CHECK(ok);
                std::vector<float> a2 = a;
                exot::add(a2.data(), b.data(), a2.data(), n);   // out aliases a
                CHECK(std::equal(a2.begin(), a2.end(), out.begin()));
                std::vector<float> b2 = b;
                exot::add(a.data(), b2.data(), b2.data(), n);   // out aliases b
                CHECK(std::equal(b2.begin(), b2.end(), out.begin()));

                std::fill(out.begin(), out.end(), 42.0f);
                exot::relu(a.data(), out.data(), n);
                ok = out[size_t(n)] == 42.0f;
                for (int64_t i = 0; i < n; ++i) ok &= out[size_t(i)] == (a[size_t(i)] > 0 ? a[size_t(i)] : 0.0f);
                CHECK(ok);
                a2 = a;
                exot::relu(a2.data(), a2.data(), n);
                CHECK(std::equal(a2.begin(), a2.end(), out.begin()));
            }
            // scale_rows on odd row lengths, and a shape large enough to be threaded.
            for (const auto& shape : {std::pair<int64_t, int64_t>{1, 1}, {3, 17}, {7, 33}, {5, 256}, {600, 513}}) {
                const int64_t rows = shape.first, C = shape.second;  // not a structured binding: INFO captures them
                INFO("scale_rows isa=" << std::string(exot::isa_name(isa)) << " rows=" << rows << " C=" << C);
                const std::vector<float> x = random_vec(size_t(rows * C), 3, -2, 2),
                                         s = random_vec(size_t(rows), 4, -2, 2);
                std::vector<float> out(size_t(rows * C) + 1, 42.0f);
                exot::scale_rows(rows, C, x.data(), s.data(), out.data());
                bool ok = out[size_t(rows * C)] == 42.0f;
                for (int64_t r = 0; r < rows; ++r)
                    for (int64_t c = 0; c < C; ++c) ok &= out[size_t(r * C + c)] == x[size_t(r * C + c)] * s[size_t(r)];
                CHECK(ok);
                std::vector<float> x2 = x;
                exot::scale_rows(rows, C, x2.data(), s.data(), x2.data());
                CHECK(std::equal(x2.begin(), x2.end(), out.begin()));
            }
        }
    }
}

TEST_CASE("sigmoid matches 1/(1+exp(-x)) on every ISA") {
    RestoreRuntime restore;
    for (Isa isa : cpu_isas()) {
        REQUIRE(exot::set_isa_limit(isa));
        for (int64_t n : kLengths) {
            std::vector<float> x = random_vec(size_t(n), 5, -30, 30);
            if (n > 4) {
                x[0] = -200.0f;   // exp(200) overflows: the result must still be 0, not NaN
                x[1] = 200.0f;
                x[2] = 0.0f;
                x[3] = -88.0f;
            }
            std::vector<float> y(size_t(n) + 1, 42.0f);
            exot::sigmoid(x.data(), y.data(), n);
            INFO("isa=" << std::string(exot::isa_name(isa)) << " n=" << n);
            double worst = 0.0;
            for (int64_t i = 0; i < n; ++i) {
                const double e = 1.0 / (1.0 + std::exp(-double(x[size_t(i)])));
                worst = std::max(worst, std::fabs(double(y[size_t(i)]) - e) / std::max(e, 1e-30));
            }
            CHECK(worst < 4e-7);
            CHECK(y[size_t(n)] == 42.0f);
            exot::sigmoid(x.data(), x.data(), n);
            CHECK(std::equal(x.begin(), x.end(), y.begin()));
        }
    }
}

TEST_CASE("elementwise kernels reject negative sizes") {
    float v[1] = {0};
    CHECK_THROWS_AS(exot::add(v, v, v, -1), std::invalid_argument);
    CHECK_THROWS_AS(exot::relu(v, v, -1), std::invalid_argument);
    CHECK_THROWS_AS(exot::sigmoid(v, v, -1), std::invalid_argument);
    CHECK_THROWS_AS(exot::exponential(v, v, -1), std::invalid_argument);
    CHECK_THROWS_AS(exot::scale_rows(-1, 2, v, v, v), std::invalid_argument);
}
