#include "kernels/ops/pooling.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/ops/x86/ops_x86.h"

namespace exot {
namespace {

void check_map(int H, int W, int C, const char* op) {
    if (H <= 0 || W <= 0 || C <= 0) throw std::invalid_argument(std::string(op) + ": H, W and C must be positive");
}

void max_pool_rows_portable(const float* in, int H, int W, int C, int k, int stride, int pad, int OW, int oh0,
                            int oh1, float* out) {
    std::vector<float> m(static_cast<size_t>(C));
    for (int oh = oh0; oh < oh1; ++oh) {
        const int h0 = std::max(0, oh * stride - pad), h1 = std::min(H, oh * stride - pad + k);
        for (int ow = 0; ow < OW; ++ow) {
            const int w0 = std::max(0, ow * stride - pad), w1 = std::min(W, ow * stride - pad + k);
            std::fill(m.begin(), m.end(), -INFINITY);
            for (int h = h0; h < h1; ++h)
                for (int w = w0; w < w1; ++w) {
                    const float* p = in + (int64_t(h) * W + w) * C;
                    for (int c = 0; c < C; ++c) m[size_t(c)] = std::max(m[size_t(c)], p[c]);
                }
            std::copy(m.begin(), m.end(), out + (int64_t(oh) * OW + ow) * C);
        }
    }
}

}  // namespace

int max_pool2d_output_size(int in, int k, int stride, int pad) {
    if (k <= 0 || stride <= 0 || pad < 0) throw std::invalid_argument("max_pool2d: kernel and stride must be positive, pad >= 0");
    if (pad > k / 2) throw std::invalid_argument("max_pool2d: pad must be at most half the kernel size");
    const int out = (in + 2 * pad - k) / stride + 1;
    if (in + 2 * pad < k || out <= 0) throw std::invalid_argument("max_pool2d: input smaller than the kernel");
    return out;
}

void max_pool2d_nhwc(const float* in, int H, int W, int C, int k, int stride, int pad, float* out) {
    check_map(H, W, C, "max_pool2d_nhwc");
    const int OH = max_pool2d_output_size(H, k, stride, pad), OW = max_pool2d_output_size(W, k, stride, pad);
    const Isa isa = active_isa();
    auto body = [&](int64_t r0, int64_t r1) {
        const int a = int(r0), b = int(r1);
        if (isa == Isa::Avx512) return x86::avx512::max_pool_rows(in, H, W, C, k, stride, pad, OW, a, b, out);
        if (isa == Isa::Avx2) return x86::avx2::max_pool_rows(in, H, W, C, k, stride, pad, OW, a, b, out);
        max_pool_rows_portable(in, H, W, C, k, stride, pad, OW, a, b, out);
    };
    // About 2^15 window reads per task make a second thread worth it.
    const int64_t work_per_row = int64_t(OW) * C * k * k;
    parallel_range(OH, std::max<int64_t>(1, (int64_t(1) << 15) / std::max<int64_t>(1, work_per_row)), body);
}

void max_pool2d_nhwc_reference(const float* in, int H, int W, int C, int k, int stride, int pad, float* out) {
    check_map(H, W, C, "max_pool2d_nhwc_reference");
    const int OH = max_pool2d_output_size(H, k, stride, pad), OW = max_pool2d_output_size(W, k, stride, pad);
    // Literal padding with -inf, every tap visited; NaN propagates as in PyTorch.
    for (int oh = 0; oh < OH; ++oh)
        for (int ow = 0; ow < OW; ++ow)
            for (int c = 0; c < C; ++c) {
                float m = -INFINITY;
                for (int kh = 0; kh < k; ++kh)
                    for (int kw = 0; kw < k; ++kw) {
                        const int h = oh * stride - pad + kh, w = ow * stride - pad + kw;
                        const float v = (h >= 0 && h < H && w >= 0 && w < W) ? in[(int64_t(h) * W + w) * C + c] : -INFINITY;
                        if (v > m || std::isnan(v)) m = v;
                    }
                out[(int64_t(oh) * OW + ow) * C + c] = m;
            }
}

void global_avg_pool_nhwc(const float* in, int H, int W, int C, float* out) {
    check_map(H, W, C, "global_avg_pool_nhwc");
    const int64_t pixels = int64_t(H) * W;
    const Isa isa = active_isa();
    // Small maps (10x10x512 in the model) take microseconds: one thread.
    if (isa == Isa::Avx512) return x86::avx512::avg_pool_channels(in, pixels, C, 0, C, out);
    if (isa == Isa::Avx2) return x86::avx2::avg_pool_channels(in, pixels, C, 0, C, out);
    std::vector<float> sum(static_cast<size_t>(C), 0.0f);
    for (int64_t p = 0; p < pixels; ++p)
        for (int c = 0; c < C; ++c) sum[size_t(c)] += in[p * C + c];
    for (int c = 0; c < C; ++c) out[c] = sum[size_t(c)] / float(pixels);
}

void global_avg_pool_nhwc_reference(const float* in, int H, int W, int C, float* out) {
    check_map(H, W, C, "global_avg_pool_nhwc_reference");
    const int64_t pixels = int64_t(H) * W;
    for (int c = 0; c < C; ++c) {
        double s = 0.0;
        for (int64_t p = 0; p < pixels; ++p) s += in[p * C + c];
        out[c] = float(s / double(pixels));
    }
}

}  // namespace exot
