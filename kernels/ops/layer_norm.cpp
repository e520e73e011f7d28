#include "kernels/ops/layer_norm.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/ops/x86/ops_x86.h"

namespace exot {
namespace {

void check_args(int64_t rows, int64_t C, const float* gamma, const float* beta, float eps, const char* op) {
    if (rows < 0 || C < 0) throw std::invalid_argument(std::string(op) + ": negative shape");
    if (rows > 0 && C > 0 && (!gamma || !beta)) throw std::invalid_argument(std::string(op) + ": gamma and beta are required");
    if (!(eps >= 0.0f)) throw std::invalid_argument(std::string(op) + ": eps must be >= 0");
}

void layer_norm_portable(int64_t rows, int64_t C, const float* x, const float* residual, const float* gamma,
                         const float* beta, float eps, float* out) {
    for (int64_t r = 0; r < rows; ++r) {
        const float* xr = x + r * C;
        float* o = out + r * C;
        const float* src = xr;
        if (residual) {
            const float* rr = residual + r * C;
            for (int64_t c = 0; c < C; ++c) o[c] = xr[c] + rr[c];
            src = o;
        }
        // Double partial sums: this scalar loop has no vector lanes to split the sum.
        double sum = 0.0;
        for (int64_t c = 0; c < C; ++c) sum += src[c];
        const float mean = float(sum / double(C));
        double sq = 0.0;
        for (int64_t c = 0; c < C; ++c) {
            const double d = double(src[c] - mean);
            sq += d * d;
        }
        const float var = float(sq / double(C));
        const float rstd = 1.0f / std::sqrt(var + eps);
        for (int64_t c = 0; c < C; ++c) o[c] = (src[c] - mean) * rstd * gamma[c] + beta[c];
    }
}

}  // namespace

void layer_norm(int64_t rows, int64_t C, const float* x, const float* residual, const float* gamma,
                const float* beta, float eps, float* out) {
    check_args(rows, C, gamma, beta, eps, "layer_norm");
    if (rows == 0 || C == 0) return;
    const Isa isa = active_isa();
    auto body = [&](int64_t r0, int64_t r1) {
        const int64_t off = r0 * C;
        const float* res = residual ? residual + off : nullptr;
        if (isa == Isa::Avx512) return x86::avx512::layer_norm_rows(r1 - r0, C, x + off, res, gamma, beta, eps, out + off);
        if (isa == Isa::Avx2) return x86::avx2::layer_norm_rows(r1 - r0, C, x + off, res, gamma, beta, eps, out + off);
        layer_norm_portable(r1 - r0, C, x + off, res, gamma, beta, eps, out + off);
    };
    constexpr int64_t kMinChunk = 1 << 14;   // floats per task worth a thread
    if (rows * C < 2 * kMinChunk) return body(0, rows);
    parallel_range(rows, std::max<int64_t>(1, kMinChunk / C), body);
}

void layer_norm_reference(int64_t rows, int64_t C, const float* x, const float* residual, const float* gamma,
                          const float* beta, float eps, float* out) {
    check_args(rows, C, gamma, beta, eps, "layer_norm_reference");
    std::vector<double> t(static_cast<size_t>(std::max<int64_t>(C, 0)));
    for (int64_t r = 0; r < rows; ++r) {
        double sum = 0.0;
        for (int64_t c = 0; c < C; ++c) {
            // The residual sum is rounded to float first, as the model adds two float tensors.
            const float v = residual ? x[r * C + c] + residual[r * C + c] : x[r * C + c];
            t[size_t(c)] = v;
            sum += v;
        }
        const double mean = sum / double(C);
        double sq = 0.0;
        for (int64_t c = 0; c < C; ++c) sq += (t[size_t(c)] - mean) * (t[size_t(c)] - mean);
        const double rstd = 1.0 / std::sqrt(sq / double(C) + double(eps));
        for (int64_t c = 0; c < C; ++c)
            out[r * C + c] = float((t[size_t(c)] - mean) * rstd * double(gamma[c]) + double(beta[c]));
    }
}

}  // namespace exot
