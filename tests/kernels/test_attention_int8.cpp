#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/attention/attention.h"
#include "kernels/attention/attention_int8.h"
#include "kernels/attention/x86/attention_codes.h"
#include "kernels/gemm/gemm_int8.h"
#include "tests/support/kernel_checks.h"

namespace {

using exot::Isa;
using namespace exot_test;

// The int8 kernel levels this CPU has (the portable one always).
std::vector<Isa> int8_levels() {
    std::vector<Isa> v{Isa::Scalar};
    if (exot::isa_supported(Isa::Avx2)) v.push_back(Isa::Avx2);
    else MESSAGE("skipped the AVX2 int8 attention: this CPU has no AVX2");
    if (exot::isa_supported(Isa::AvxVnni)) v.push_back(Isa::AvxVnni);
    else MESSAGE("skipped the AVX-VNNI int8 attention: this CPU has no AVX-VNNI");
    if (exot::isa_supported(Isa::Avx512) && exot::cpu_features().avx512_vnni) v.push_back(Isa::Avx512);
    else MESSAGE("skipped the AVX512_VNNI int8 attention: this CPU has no AVX-512 VNNI");
    return v;
}

struct Case {
    int64_t L, S;
    int heads, hd;
    bool mask;          // the last third of the keys padded
    float value_range;  // q, k, v uniform in [-range, range]
};

struct Inputs {
    int64_t width, ld;
    std::vector<float> q, k, v;
    std::vector<uint8_t> mask;
};

Inputs make_inputs(const Case& c, uint32_t seed) {
    Inputs in;
    in.width = int64_t(c.heads) * c.hd;
    in.ld = in.width + 3;
    std::mt19937 rng(seed);
    in.q = random_vec(size_t(std::max<int64_t>(c.L, 1) * in.ld), rng, -c.value_range, c.value_range);
    in.k = random_vec(size_t(std::max<int64_t>(c.S, 1) * in.ld), rng, -c.value_range, c.value_range);
    in.v = random_vec(size_t(std::max<int64_t>(c.S, 1) * in.ld), rng, -c.value_range, c.value_range);
    in.mask.assign(size_t(c.S), 0);
    if (c.mask)
        for (int64_t s = c.S - c.S / 3; s < c.S; ++s) in.mask[size_t(s)] = 1;
    return in;
}

// Relative L2 distance of the first `width` columns of each row.
double rel_l2(const std::vector<float>& got, const std::vector<float>& ref, int64_t rows, int64_t width, int64_t ld) {
    double num = 0.0, den = 0.0;
    for (int64_t i = 0; i < rows; ++i)
        for (int64_t j = 0; j < width; ++j) {
            const double d = double(got[size_t(i * ld + j)]) - double(ref[size_t(i * ld + j)]);
            num += d * d;
            den += double(ref[size_t(i * ld + j)]) * double(ref[size_t(i * ld + j)]);
        }
    return den > 0.0 ? std::sqrt(num / den) : std::sqrt(num);
}

// Against the plain int8 arithmetic and against fp32 attention, at every int8 level and 1 and 2
// threads; returns the largest relative L2 distance from fp32 seen.
double check_case(const Case& c, uint32_t seed, double fp32_bound) {
    const Inputs in = make_inputs(c, seed);
    const uint8_t* mp = c.mask ? in.mask.data() : nullptr;
    const float scale = 1.0f / std::sqrt(float(c.hd));
    const int64_t ldo = in.width + 5;
    const size_t out_size = size_t(std::max<int64_t>(c.L, 1) * ldo);
    std::vector<float> fp32(out_size, -7.0f);
    exot::attention_reference(c.L, c.S, c.heads, c.hd, in.q.data(), in.ld, in.k.data(), in.ld, in.v.data(), in.ld, mp,
                              scale, fp32.data(), ldo);
    RestoreRuntime restore;
    double worst_fp32 = 0.0;
    for (Isa level : int8_levels()) {
        REQUIRE(exot::set_isa_limit(level));
        std::vector<float> ref(out_size, -7.0f);
        exot::attention_int8_reference(c.L, c.S, c.heads, c.hd, in.q.data(), in.ld, in.k.data(), in.ld, in.v.data(),
                                       in.ld, mp, scale, ref.data(), ldo);
        std::vector<float> first;
        for (int threads : {1, 2}) {
            exot::set_num_threads(threads);
            std::vector<float> out(out_size, -7.0f);   // -7 marks the columns that must stay untouched
            exot::attention_int8(c.L, c.S, c.heads, c.hd, in.q.data(), in.ld, in.k.data(), in.ld, in.v.data(), in.ld,
                                 mp, scale, out.data(), ldo);
            INFO("level=" << exot::isa_name(level) << " threads=" << threads << " L=" << c.L << " S=" << c.S
                          << " heads=" << c.heads << " hd=" << c.hd << " mask=" << c.mask);
            bool untouched = true;
            for (int64_t i = 0; i < c.L; ++i)
                for (int64_t j = in.width; j < ldo; ++j) untouched &= out[size_t(i * ldo + j)] == -7.0f;
            CHECK(untouched);
            // The same codes and integer sums: only the fp32 softmax (against double) can move
            // a weight's code by one, which moves an output by at most range / 255.
            const double to_ref = rel_l2(out, ref, c.L, in.width, ldo);
            CHECK(to_ref <= 2e-3);
            double worst = 0.0;
            for (int64_t i = 0; i < c.L; ++i)
                for (int64_t j = 0; j < in.width; ++j)
                    worst = std::max(worst, double(std::fabs(out[size_t(i * ldo + j)] - ref[size_t(i * ldo + j)])));
            CHECK(worst <= c.value_range / 255.0 + 1e-5);
            const double to_fp32 = rel_l2(out, fp32, c.L, in.width, ldo);
            CHECK(to_fp32 <= fp32_bound);
            worst_fp32 = std::max(worst_fp32, to_fp32);
            if (threads == 1) first = out;
            else CHECK(out == first);   // tasks do not depend on the thread count
        }
    }
    return worst_fp32;
}

}  // namespace

TEST_CASE("int8 attention: the plain int8 arithmetic, and within bounds of fp32, on odd shapes and every level") {
    const std::vector<Case> cases = {
        {37, 53, 3, 20, true, 1.0f},     // head_dim not a multiple of 4: padded quads
        {8, 33, 4, 32, false, 1.0f},     // smallest int8 L
        {65, 40, 1, 65, true, 1.0f},     // a second query tile of one row; wide head
        {19, 1, 3, 24, false, 1.0f},     // a single key
        {100, 131, 8, 32, true, 1.0f},
        {40, 70, 2, 32, false, 3.0f},    // a sharper softmax
    };
    uint32_t seed = 11;
    for (const Case& c : cases) {
        const double worst = check_case(c, seed++, 0.03);
        MESSAGE("L=" << c.L << " S=" << c.S << " hd=" << c.hd << ": relative L2 from fp32 at most " << worst);
    }
}

TEST_CASE("int8 attention on the encoder shape: 528 tokens, 8 heads of 32") {
    const double worst = check_case({528, 528, 8, 32, false, 1.0f}, 99, 0.03);
    MESSAGE("encoder shape: relative L2 from fp32 at most " << worst);
}

TEST_CASE("int8 attention: zero rows without keys, the fp32 kernel below 8 queries, out over q, bad shapes") {
    RestoreRuntime restore;
    for (const Case& c : {Case{9, 31, 2, 16, true, 1.0f}, Case{12, 0, 2, 8, false, 1.0f}}) {
        Inputs in = make_inputs(c, 3);
        if (c.S > 0) std::fill(in.mask.begin(), in.mask.end(), 1);   // every key padded
        std::vector<float> out(size_t(c.L * in.ld), -7.0f);
        exot::attention_int8(c.L, c.S, c.heads, c.hd, in.q.data(), in.ld, in.k.data(), in.ld, in.v.data(), in.ld,
                             c.S > 0 ? in.mask.data() : nullptr, 0.25f, out.data(), in.ld);
        for (int64_t i = 0; i < c.L; ++i)
            for (int64_t j = 0; j < in.width; ++j) CHECK(out[size_t(i * in.ld + j)] == 0.0f);
    }
    {
        const Case c{5, 40, 2, 16, false, 1.0f};
        const Inputs in = make_inputs(c, 4);
        std::vector<float> a(size_t(c.L * in.ld), 0.f), b(a.size(), 0.f);
        exot::attention_int8(c.L, c.S, c.heads, c.hd, in.q.data(), in.ld, in.k.data(), in.ld, in.v.data(), in.ld,
                             nullptr, 0.25f, a.data(), in.ld);
        exot::attention(c.L, c.S, c.heads, c.hd, in.q.data(), in.ld, in.k.data(), in.ld, in.v.data(), in.ld, nullptr,
                        0.25f, b.data(), in.ld);
        CHECK(a == b);
    }
    {
        const Case c{70, 50, 2, 16, false, 1.0f};
        Inputs in = make_inputs(c, 5);
        std::vector<float> ref(in.q.size(), 0.f);
        exot::set_num_threads(2);
        exot::attention_int8(c.L, c.S, c.heads, c.hd, in.q.data(), in.ld, in.k.data(), in.ld, in.v.data(), in.ld,
                             nullptr, 0.25f, ref.data(), in.ld);
        exot::attention_int8(c.L, c.S, c.heads, c.hd, in.q.data(), in.ld, in.k.data(), in.ld, in.v.data(), in.ld,
                             nullptr, 0.25f, in.q.data(), in.ld);
        for (int64_t i = 0; i < c.L; ++i)
            for (int64_t j = 0; j < in.width; ++j) CHECK(in.q[size_t(i * in.ld + j)] == ref[size_t(i * in.ld + j)]);
    }
    std::vector<float> x(16 * 16, 0.5f);
    CHECK_THROWS_AS(exot::attention_int8(9, 4, 2, 8, x.data(), 8, x.data(), 16, x.data(), 16, nullptr, 1.f, x.data(), 16),
                    std::invalid_argument);
    CHECK_THROWS_AS(exot::attention_int8(9, 4, 0, 8, x.data(), 16, x.data(), 16, x.data(), 16, nullptr, 1.f, x.data(), 16),
                    std::invalid_argument);
    // A non-finite key comes out as NaN (as in fp32), not as a finite wrong answer.
    std::vector<float> keys = x;
    keys[16 + 3] = NAN;
    std::vector<float> out(9 * 16, 0.f);
    exot::attention_int8(9, 4, 2, 8, x.data(), 16, keys.data(), 16, x.data(), 16, nullptr, 1.f, out.data(), 16);
    for (int64_t i = 0; i < 9; ++i) CHECK(std::isnan(out[size_t(i * 16)]));
}

TEST_CASE("softmax codes (AVX2, AVX-512): round(255 exp(x - max)) within one code, sums within 5e-5, masked and NaN scores") {
    using Fn = void (*)(int64_t, int64_t, const float*, int64_t, uint8_t*, int64_t, float*);
    std::vector<std::pair<const char*, Fn>> forms;
    if (exot::isa_supported(Isa::Avx2)) forms.push_back({"avx2", exot::x86::softmax_codes_avx2});
    else MESSAGE("skipped the AVX2 softmax codes: this CPU has no AVX2");
    if (exot::isa_supported(Isa::Avx512)) forms.push_back({"avx512", exot::x86::softmax_codes_avx512});
    else MESSAGE("skipped the AVX-512 softmax codes: this CPU has no AVX-512");
    for (const auto& form : forms) {
        const char* name = form.first;   // not a structured binding: clang cannot capture those in INFO
        const Fn fn = form.second;
        for (int64_t n : {1, 7, 8, 15, 16, 33, 528}) {
            const int64_t rows = 4, ldx = n + 3, ldc = n + 5;
            std::vector<float> x = random_vec(size_t(rows * ldx), uint32_t(n), -12.f, 12.f);
            if (n > 2) x[1] = -INFINITY;                    // a masked key in row 0
            if (n > 4) x[size_t(2 * ldx + 3)] = NAN;        // a NaN score in row 2
            std::vector<uint8_t> codes(size_t(rows * ldc), 0xaa);
            std::vector<float> sums(size_t(rows), 0.f);
            fn(rows, n, x.data(), ldx, codes.data(), ldc, sums.data());
            INFO(name << " n " << n);
            for (int64_t r = 0; r < rows; ++r) {
                if (n > 4 && r == 2) {
                    CHECK(std::isnan(sums[size_t(r)]));
                    continue;
                }
                double m = -INFINITY, sum = 0.0;
                for (int64_t i = 0; i < n; ++i) m = std::max(m, double(x[size_t(r * ldx + i)]));
                int off = 0, at_max = 0;
                for (int64_t i = 0; i < n; ++i) {
                    const double e = std::exp(double(x[size_t(r * ldx + i)]) - m);
                    sum += e;
                    const int code = codes[size_t(r * ldc + i)];
                    off += std::abs(code - int(std::nearbyint(255.0 * e))) > 1;
                    at_max += code == 255;
                }
                CHECK(off == 0);
                CHECK(at_max >= 1);   // the row's largest weight is code 255
                CHECK(std::fabs(double(sums[size_t(r)]) - sum) <= 5e-5 * sum);   // the polynomial: 4.2e-5 at most
                for (int64_t i = n; i < ldc; ++i) CHECK(codes[size_t(r * ldc + i)] == 0xaa);   // not written past n
            }
            if (n > 2) CHECK(codes[1] == 0);
        }
    }
}
