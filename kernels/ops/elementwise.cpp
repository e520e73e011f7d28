#include "kernels/ops/elementwise.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/ops/x86/ops_x86.h"

namespace exot {
namespace {

// Below this many floats a second thread costs more than it saves.
constexpr int64_t kMinChunk = 1 << 15;

void check_count(int64_t n, const char* op) {
    if (n < 0) throw std::invalid_argument(std::string(op) + ": negative element count");
}

// Runs body(begin, end) over [0, n) in chunks on the pool.
template <class Body>
void split(int64_t n, Body body) {
    if (n < 2 * kMinChunk) {
        body(int64_t(0), n);
        return;
    }
    parallel_range(n, kMinChunk, [&](int64_t b, int64_t e) { body(b, e); });
}

}  // namespace

void add(const float* a, const float* b, float* out, int64_t n) {
    check_count(n, "add");
    const Isa isa = active_isa();
    split(n, [&](int64_t i0, int64_t i1) {
        if (isa == Isa::Avx512) return x86::avx512::add(a + i0, b + i0, out + i0, i1 - i0);
        if (isa == Isa::Avx2) return x86::avx2::add(a + i0, b + i0, out + i0, i1 - i0);
        for (int64_t i = i0; i < i1; ++i) out[i] = a[i] + b[i];
    });
}

void relu(const float* x, float* out, int64_t n) {
    check_count(n, "relu");
    const Isa isa = active_isa();
    split(n, [&](int64_t i0, int64_t i1) {
        if (isa == Isa::Avx512) return x86::avx512::relu(x + i0, out + i0, i1 - i0);
        if (isa == Isa::Avx2) return x86::avx2::relu(x + i0, out + i0, i1 - i0);
        for (int64_t i = i0; i < i1; ++i) out[i] = x[i] > 0.0f ? x[i] : 0.0f;
    });
}

void sigmoid(const float* x, float* out, int64_t n) {
    check_count(n, "sigmoid");
    const Isa isa = active_isa();
    split(n, [&](int64_t i0, int64_t i1) {
        if (isa == Isa::Avx512) return x86::avx512::sigmoid(x + i0, out + i0, i1 - i0);
        if (isa == Isa::Avx2) return x86::avx2::sigmoid(x + i0, out + i0, i1 - i0);
        for (int64_t i = i0; i < i1; ++i) out[i] = 1.0f / (1.0f + std::exp(-x[i]));
    });
}

void exponential(const float* x, float* out, int64_t n) {
    check_count(n, "exponential");
    const Isa isa = active_isa();
    split(n, [&](int64_t i0, int64_t i1) {
        if (isa == Isa::Avx512) return x86::avx512::exp_values(x + i0, out + i0, i1 - i0);
        if (isa == Isa::Avx2) return x86::avx2::exp_values(x + i0, out + i0, i1 - i0);
        for (int64_t i = i0; i < i1; ++i) out[i] = std::exp(x[i]);
    });
}

void scale_rows(int64_t rows, int64_t C, const float* x, const float* row_scale, float* out) {
    if (rows < 0 || C < 0) throw std::invalid_argument("scale_rows: negative shape");
    if (rows == 0 || C == 0) return;
    const Isa isa = active_isa();
    auto body = [&](int64_t r0, int64_t r1) {
        const int64_t off = r0 * C;
        if (isa == Isa::Avx512) return x86::avx512::scale_rows(r1 - r0, C, x + off, row_scale + r0, out + off);
        if (isa == Isa::Avx2) return x86::avx2::scale_rows(r1 - r0, C, x + off, row_scale + r0, out + off);
        for (int64_t r = r0; r < r1; ++r)
            for (int64_t c = 0; c < C; ++c) out[r * C + c] = x[r * C + c] * row_scale[r];
    };
    if (rows * C < 2 * kMinChunk) return body(0, rows);
    parallel_range(rows, std::max<int64_t>(1, kMinChunk / C), body);
}

}  // namespace exot
