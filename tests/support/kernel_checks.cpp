#include "tests/support/kernel_checks.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

namespace exot_test {

std::vector<exot::Isa> cpu_isas() {
    std::vector<exot::Isa> r;
    for (exot::Isa i : {exot::Isa::Scalar, exot::Isa::Avx2, exot::Isa::Avx512})
        if (int(i) <= int(exot::best_supported_isa())) r.push_back(i);
    return r;
}

IsaGuard::~IsaGuard() {
    exot::set_isa_limit(exot::best_supported_isa());
    exot::set_num_threads(1);
}

RestoreRuntime::~RestoreRuntime() {
    exot::set_isa_limit(isa);
    exot::set_num_threads(threads);
}

std::vector<float> random_vec(size_t n, std::mt19937& rng, float lo, float hi) {
    std::uniform_real_distribution<float> u(lo, hi);
    std::vector<float> v(n);
    for (auto& x : v) x = u(rng);
    return v;
}

std::vector<float> random_vec(size_t n, uint32_t seed, float lo, float hi) {
    std::mt19937 rng(seed);
    return random_vec(n, rng, lo, hi);
}

double max_abs_diff(const float* a, const float* b, size_t n) {
    double m = 0;
    for (size_t i = 0; i < n; ++i) {
        const double d = std::fabs(static_cast<double>(a[i]) - b[i]);
        if (!(d <= m)) m = d;  // NaN propagates as the worst case
    }
    return m;
}

double max_abs(const float* a, size_t n) {
    double m = 0;
    for (size_t i = 0; i < n; ++i) m = std::fmax(m, std::fabs(static_cast<double>(a[i])));
    return m;
}

void check_close_to_scale(const std::vector<float>& got, const std::vector<float>& ref, int64_t reduction,
                          const std::string& what) {
    REQUIRE(got.size() == ref.size());
    const double scale = std::max(1.0, max_abs(ref.data(), ref.size()));
    const double diff = max_abs_diff(got.data(), ref.data(), ref.size());
    const double tol = 1e-5 * std::sqrt(static_cast<double>(reduction)) * scale;
    INFO(what << " max diff " << diff << " tol " << tol);
    CHECK(diff <= tol);
}

bool all_finite(const std::vector<float>& v) {
    return std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); });
}

}  // namespace exot_test
