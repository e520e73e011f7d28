#include "kernels/ops/softmax.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/ops/x86/ops_x86.h"

namespace exot {
namespace {

void softmax_rows_portable(int64_t rows, int64_t n, const float* x, float* out) {
    for (int64_t r = 0; r < rows; ++r) {
        const float* xr = x + r * n;
        float* o = out + r * n;
        float m = -INFINITY;
        for (int64_t i = 0; i < n; ++i) m = std::max(m, xr[i]);
        float sum = 0.0f;
        for (int64_t i = 0; i < n; ++i) {
            o[i] = std::exp(xr[i] - m);
            sum += o[i];
        }
        const float inv = 1.0f / sum;
        for (int64_t i = 0; i < n; ++i) o[i] *= inv;
    }
}

}  // namespace

void softmax_rows(int64_t rows, int64_t n, const float* x, float* out) {
    if (rows < 0 || n < 0) throw std::invalid_argument("softmax_rows: negative shape");
    if (rows == 0 || n == 0) return;
    const Isa isa = active_isa();
    auto body = [&](int64_t r0, int64_t r1) {
        const int64_t off = r0 * n;
        if (isa == Isa::Avx512) return x86::avx512::softmax_rows(r1 - r0, n, x + off, out + off);
        if (isa == Isa::Avx2) return x86::avx2::softmax_rows(r1 - r0, n, x + off, out + off);
        softmax_rows_portable(r1 - r0, n, x + off, out + off);
    };
    constexpr int64_t kMinChunk = 1 << 14;   // floats per task worth a thread
    if (rows * n < 2 * kMinChunk) return body(0, rows);
    parallel_range(rows, std::max<int64_t>(1, kMinChunk / n), body);
}

void softmax_rows_reference(int64_t rows, int64_t n, const float* x, float* out) {
    if (rows < 0 || n < 0) throw std::invalid_argument("softmax_rows_reference: negative shape");
    for (int64_t r = 0; r < rows; ++r) {
        const float* xr = x + r * n;
        double m = -INFINITY;
        for (int64_t i = 0; i < n; ++i) m = std::max(m, double(xr[i]));
        double sum = 0.0;
        for (int64_t i = 0; i < n; ++i) sum += std::exp(double(xr[i]) - m);
        for (int64_t i = 0; i < n; ++i) out[r * n + i] = float(std::exp(double(xr[i]) - m) / sum);
    }
}

}  // namespace exot
