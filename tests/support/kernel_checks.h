// Checking kernels against references: the ISAs this CPU can run, guards that restore the
// ISA limit and thread count a test changes, seeded random inputs (the same values on every
// run and machine), and error measures.
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"

namespace exot_test {

// Scalar, then AVX2 and AVX-512 where this CPU has them: the kernels a test can run here.
std::vector<exot::Isa> cpu_isas();

// Restores the best ISA and one thread when a kernel test that lowered them ends.
struct IsaGuard {
    ~IsaGuard();
};

// Restores the ISA limit and thread count a test case started with, even on failure.
struct RestoreRuntime {
    exot::Isa isa = exot::active_isa();
    int threads = exot::num_threads();
    ~RestoreRuntime();
};

// n uniform values in [lo, hi) from a fixed seed.
std::vector<float> random_vec(size_t n, uint32_t seed, float lo = -1.f, float hi = 1.f);
// n uniform values in [lo, hi), continuing the stream of `rng` (several tensors from one seed).
std::vector<float> random_vec(size_t n, std::mt19937& rng, float lo, float hi);

// max |a - b| (NaN counts as the worst case) and max |b|, for "error relative to the
// reference's scale" checks.
double max_abs_diff(const float* a, const float* b, size_t n);
double max_abs(const float* a, size_t n);

// Checks got against ref within fp32 rounding of sums of `reduction` products:
// 1e-5 * sqrt(reduction) * max(1, max |ref|). Sizes must match (REQUIRE).
void check_close_to_scale(const std::vector<float>& got, const std::vector<float>& ref, int64_t reduction,
                          const std::string& what);

// Every value is finite.
bool all_finite(const std::vector<float>& v);

}  // namespace exot_test
