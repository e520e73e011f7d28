#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/attention/attention.h"
#include "tests/support/kernel_checks.h"

namespace {

using exot::Isa;
using namespace exot_test;

enum class MaskKind { None, Random, AllButOne, All, Prefix };

struct Case {
    int64_t L, S;
    int heads, hd;
    MaskKind mask;
    int layout;       // 0: separate buffers, ld = width + 3; 1: column slices of one
                      // [tokens, 3*width + 5] buffer (packed QKV); 2: separate, ld = width
    float value_range;
};

std::vector<uint8_t> make_mask(int64_t S, MaskKind kind, std::mt19937& rng) {
    std::vector<uint8_t> m(static_cast<size_t>(S), 0);
    if (kind == MaskKind::Random) {
        std::bernoulli_distribution b(0.6);
        for (auto& x : m) x = b(rng) ? 1 : 0;
    } else if (kind == MaskKind::AllButOne) {
        std::fill(m.begin(), m.end(), 1);
        if (S > 0) m[size_t(S / 2)] = 0;
    } else if (kind == MaskKind::All) {
        std::fill(m.begin(), m.end(), 1);
    } else if (kind == MaskKind::Prefix) {
        // Padding at the end, as for a short template sequence.
        for (int64_t s = S - S / 3; s < S; ++s) m[size_t(s)] = 2;
    }
    return m;
}

// Runs the kernel on every ISA and compares with the reference; returns max |diff| seen.
void check_case(const Case& c, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-c.value_range, c.value_range);
    const int64_t width = int64_t(c.heads) * c.hd;
    const int64_t rows = std::max(c.L, c.S);
    const bool packed = c.layout == 1;
    const int64_t ld = packed ? 3 * width + 5 : c.layout == 2 ? width : width + 3;
    std::vector<float> qkv(static_cast<size_t>(rows * ld) * (packed ? 1 : 3));
    for (auto& x : qkv) x = u(rng);
    const float* q = qkv.data();
    const float* k = packed ? qkv.data() + width : qkv.data() + rows * ld;
    const float* v = packed ? qkv.data() + 2 * width : qkv.data() + 2 * rows * ld;
    const std::vector<uint8_t> mask = make_mask(c.S, c.mask, rng);
    const uint8_t* mp = c.mask == MaskKind::None ? nullptr : mask.data();
    const float scale = 1.0f / std::sqrt(float(c.hd));
    const int64_t ldo = width + 7;
    std::vector<float> ref(static_cast<size_t>(std::max<int64_t>(c.L, 1) * ldo), -7.0f);
    exot::attention_reference(c.L, c.S, c.heads, c.hd, q, ld, k, ld, v, ld, mp, scale, ref.data(), ldo);

    RestoreRuntime restore;
    for (Isa isa : cpu_isas()) {
        REQUIRE(exot::set_isa_limit(isa));
        std::vector<float> first;
        for (int threads : {1, 2}) {
            exot::set_num_threads(threads);
            std::vector<float> out(ref.size(), -7.0f);   // -7 marks the columns that must stay untouched
            exot::attention(c.L, c.S, c.heads, c.hd, q, ld, k, ld, v, ld, mp, scale, out.data(), ldo);
            double worst = 0.0, largest = 0.0;
            bool untouched_ok = true;
            for (int64_t i = 0; i < c.L; ++i) {
                for (int64_t j = 0; j < width; ++j)
                {
                    worst = std::max(worst, double(std::fabs(out[size_t(i * ldo + j)] - ref[size_t(i * ldo + j)])));
                    largest = std::max(largest, double(std::fabs(out[size_t(i * ldo + j)])));
                }
                for (int64_t j = width; j < ldo; ++j) untouched_ok &= out[size_t(i * ldo + j)] == -7.0f;
            }
            INFO("isa=" << std::string(exot::isa_name(isa)) << " threads=" << threads << " L=" << c.L << " S=" << c.S
                        << " heads=" << c.heads << " hd=" << c.hd << " mask=" << int(c.mask));
            // Outputs are convex combinations of v: bounded by value_range.
            CHECK(worst <= 4e-6 * c.value_range);
            CHECK(untouched_ok);
            if (c.mask == MaskKind::All || c.S == 0) CHECK(largest == 0.0);
            // Tasks do not depend on the thread count: results are identical.
            if (threads == 1) first = out;
            else CHECK(out == first);
        }
    }
}

}  // namespace

TEST_CASE("attention matches the reference on odd shapes, masks and every ISA") {
    const std::vector<Case> cases = {
        {37, 53, 3, 20, MaskKind::Random, 0, 1.0f},
        {33, 29, 2, 32, MaskKind::AllButOne, 1, 1.0f},
        {16, 16, 1, 16, MaskKind::None, 2, 1.0f},
        {47, 61, 2, 8, MaskKind::Random, 1, 2.0f},
        {20, 17, 2, 7, MaskKind::Prefix, 0, 1.0f},
        {65, 40, 1, 65, MaskKind::Random, 0, 1.0f},     // head_dim past one column block
        {19, 1, 3, 24, MaskKind::None, 2, 1.0f},        // a single key
        {9, 31, 2, 32, MaskKind::All, 0, 1.0f},         // all keys padded: zero rows
        {9, 0, 2, 8, MaskKind::None, 0, 1.0f},          // no keys at all: zero rows
        {40, 70, 2, 32, MaskKind::Random, 1, 4.0f},     // sharp softmax (scores up to ~90)
        {8, 33, 4, 20, MaskKind::Random, 0, 1.0f},      // smallest L on the tile path
        {100, 131, 8, 32, MaskKind::Prefix, 2, 1.0f},   // ld = 256 as in a separate Q buffer
        // Few query rows: the row path (decoder cross-attention is L = 1).
        {1, 528, 8, 32, MaskKind::Prefix, 1, 1.0f},
        {1, 37, 2, 20, MaskKind::AllButOne, 0, 1.0f},
        {3, 45, 3, 17, MaskKind::Random, 2, 1.0f},
        {7, 12, 1, 64, MaskKind::All, 0, 1.0f},
        {2, 0, 2, 8, MaskKind::None, 0, 1.0f},          // no keys at all: zero rows
    };
    uint32_t seed = 1;
    for (const Case& c : cases) check_case(c, seed++);
}

TEST_CASE("attention on the encoder shape: 528 tokens, 8 heads of 32, packed QKV, padded keys") {
    check_case({528, 528, 8, 32, MaskKind::Prefix, 1, 1.0f}, 99);
}

TEST_CASE("attention may write over q, and rejects bad shapes") {
    RestoreRuntime restore;
    const int64_t L = 21, S = 19, width = 2 * 12;
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1, 1);
    std::vector<float> q(L * width), k(S * width), v(S * width), ref(L * width);
    for (auto* b : {&q, &k, &v})
        for (auto& x : *b) x = u(rng);
    exot::attention_reference(L, S, 2, 12, q.data(), width, k.data(), width, v.data(), width, nullptr, 0.3f,
                              ref.data(), width);
    for (Isa isa : cpu_isas()) {
        REQUIRE(exot::set_isa_limit(isa));
        std::vector<float> qo = q;
        exot::attention(L, S, 2, 12, qo.data(), width, k.data(), width, v.data(), width, nullptr, 0.3f, qo.data(),
                        width);
        CHECK(exot_test::max_abs_diff(qo.data(), ref.data(), ref.size()) < 4e-6);
    }
    float dummy[64] = {};
    CHECK_THROWS_AS(exot::attention(2, 2, 0, 4, dummy, 4, dummy, 4, dummy, 4, nullptr, 1.f, dummy, 4),
                    std::invalid_argument);
    CHECK_THROWS_AS(exot::attention(2, 2, 2, 4, dummy, 4, dummy, 8, dummy, 8, nullptr, 1.f, dummy, 8),
                    std::invalid_argument);
    CHECK_THROWS_AS(exot::attention(-1, 2, 1, 4, dummy, 4, dummy, 4, dummy, 4, nullptr, 1.f, dummy, 4),
                    std::invalid_argument);
    CHECK_THROWS_AS(exot::attention(2, 2, 1, 4, dummy, 4, nullptr, 4, dummy, 4, nullptr, 1.f, dummy, 4),
                    std::invalid_argument);
}

TEST_CASE("attention timing on the encoder shape (printed, not checked)") {
    RestoreRuntime restore;
    const int64_t L = 528, S = 528, ld = 768;
    std::vector<float> qkv(L * ld);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1, 1);
    for (auto& x : qkv) x = u(rng);
    std::vector<uint8_t> mask(S, 0);
    for (int64_t s = 500; s < S; ++s) mask[size_t(s)] = 1;
    std::vector<float> out(L * 256);
    for (Isa isa : cpu_isas()) {
        if (isa == Isa::Scalar) continue;
        exot::set_isa_limit(isa);
        for (int threads : {1, 2}) {
            exot::set_num_threads(threads);
            std::vector<double> ms;
            for (int rep = 0; rep < 12; ++rep) {
                const auto t0 = std::chrono::steady_clock::now();
                exot::attention(L, S, 8, 32, qkv.data(), ld, qkv.data() + 256, ld, qkv.data() + 512, ld, mask.data(),
                                1.0f / std::sqrt(32.0f), out.data(), 256);
                ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
            }
            std::sort(ms.begin(), ms.end());
            MESSAGE("attention 528x528 8x32 " << std::string(exot::isa_name(isa)) << " threads=" << threads << ": median "
                                              << ms[ms.size() / 2] << " ms, min " << ms[0] << " ms");
        }
    }
}
