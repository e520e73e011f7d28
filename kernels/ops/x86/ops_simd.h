// Loop bodies of the non-GEMM kernels, written once over a vector-ops struct V (VecAvx2 in
// vec_avx2.h, VecAvx512 in vec_avx512.h) and instantiated in ops_avx2.cpp / ops_avx512.cpp.
// Everything here is a template on V, so each ISA file gets its own copy compiled with its flags.
//
// Every loop is a full-vector body plus one masked tail, so no length needs to be a multiple
// of the vector width and nothing is read or written past the end of a row.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace exot {
namespace x86 {

template <class V>
void exp_values(const float* x, float* out, int64_t n) {
    constexpr int W = V::kWidth;
    int64_t i = 0;
    for (; i + W <= n; i += W) V::store(out + i, V::exp(V::load(x + i)));
    if (i < n) V::store_partial(out + i, V::exp(V::load_partial(x + i, int(n - i))), int(n - i));
}

template <class V>
void add_values(const float* a, const float* b, float* out, int64_t n) {
    constexpr int W = V::kWidth;
    int64_t i = 0;
    for (; i + W <= n; i += W) V::store(out + i, V::add(V::load(a + i), V::load(b + i)));
    if (i < n) {
        const int t = int(n - i);
        V::store_partial(out + i, V::add(V::load_partial(a + i, t), V::load_partial(b + i, t)), t);
    }
}

// max(x, 0) with x as the first operand: a NaN input comes out as 0 from maxps, while
// torch.relu keeps NaN; (x > 0 ? x : 0) is what maxps gives for every other input.
template <class V>
void relu_values(const float* x, float* out, int64_t n) {
    constexpr int W = V::kWidth;
    const typename V::T z = V::zero();
    int64_t i = 0;
    for (; i + W <= n; i += W) V::store(out + i, V::max(V::load(x + i), z));
    if (i < n) V::store_partial(out + i, V::max(V::load_partial(x + i, int(n - i)), z), int(n - i));
}

// 1 / (1 + exp(-x)), the form PyTorch's vectorised sigmoid uses.
template <class V>
void sigmoid_values(const float* x, float* out, int64_t n) {
    constexpr int W = V::kWidth;
    const typename V::T one = V::set1(1.0f), zero = V::zero();
    auto f = [&](typename V::T v) { return V::div(one, V::add(one, V::exp(V::sub(zero, v)))); };
    int64_t i = 0;
    for (; i + W <= n; i += W) V::store(out + i, f(V::load(x + i)));
    if (i < n) V::store_partial(out + i, f(V::load_partial(x + i, int(n - i))), int(n - i));
}

template <class V>
void scale_row(int64_t C, const float* x, float s, float* out) {
    constexpr int W = V::kWidth;
    const typename V::T sv = V::set1(s);
    int64_t i = 0;
    for (; i + W <= C; i += W) V::store(out + i, V::mul(V::load(x + i), sv));
    if (i < C) V::store_partial(out + i, V::mul(V::load_partial(x + i, int(C - i)), sv), int(C - i));
}

// Largest value of x[0, n); -inf for n == 0.
template <class V>
float max_of(const float* x, int64_t n) {
    constexpr int W = V::kWidth;
    const typename V::T ninf = V::set1(-INFINITY);
    typename V::T m0 = ninf, m1 = ninf;
    int64_t i = 0;
    for (; i + 2 * W <= n; i += 2 * W) {
        m0 = V::max(m0, V::load(x + i));
        m1 = V::max(m1, V::load(x + i + W));
    }
    for (; i + W <= n; i += W) m0 = V::max(m0, V::load(x + i));
    float m = V::reduce_max(V::max(m0, m1));
    for (; i < n; ++i) m = std::max(m, x[i]);
    return m;
}

// out[i] = exp(x[i] - m); returns the sum of the out values (float, vector lanes).
template <class V>
float exp_shifted_sum(const float* x, float m, float* out, int64_t n) {
    constexpr int W = V::kWidth;
    const typename V::T mv = V::set1(m);
    typename V::T s0 = V::zero(), s1 = V::zero();
    int64_t i = 0;
    for (; i + 2 * W <= n; i += 2 * W) {
        const typename V::T e0 = V::exp(V::sub(V::load(x + i), mv));
        const typename V::T e1 = V::exp(V::sub(V::load(x + i + W), mv));
        V::store(out + i, e0);
        V::store(out + i + W, e1);
        s0 = V::add(s0, e0);
        s1 = V::add(s1, e1);
    }
    for (; i + W <= n; i += W) {
        const typename V::T e = V::exp(V::sub(V::load(x + i), mv));
        V::store(out + i, e);
        s0 = V::add(s0, e);
    }
    if (i < n) {
        const int t = int(n - i);
        // Masked-off lanes load 0 and exp(0 - m) is not 0: keep only the first t lanes.
        const typename V::T e = V::first_lanes(V::exp(V::sub(V::load_partial(x + i, t), mv)), t);
        V::store_partial(out + i, e, t);
        s0 = V::add(s0, e);
    }
    return V::reduce_add(V::add(s0, s1));
}

// Row softmax, max-subtracted, normalised by multiplying with 1/sum (PyTorch's last-dim
// softmax does the same). A row that is all -inf comes out as NaN, as in PyTorch.
template <class V>
void softmax_row(const float* x, float* out, int64_t n) {
    if (n <= 0) return;
    const float m = max_of<V>(x, n);
    const float sum = exp_shifted_sum<V>(x, m, out, n);
    scale_row<V>(n, out, 1.0f / sum, out);
}

// LayerNorm of one row of C values (x + residual when residual is given), two passes in float
// with vector partial sums; out may alias x. The output is (x - mean) * rstd * gamma + beta:
// PyTorch computes x*rstd - mean*rstd instead, which differs by rounding only and loses
// digits when |mean| >> std (and keeps a constant row from normalising to exactly beta).
template <class V>
void layer_norm_row(int64_t C, const float* x, const float* residual, const float* gamma, const float* beta,
                    float eps, float* out) {
    using T = typename V::T;
    constexpr int W = V::kWidth;
    const float* src = x;
    T s0 = V::zero(), s1 = V::zero();
    int64_t i = 0;
    if (residual) {
        // The sum is stored into out first; out may be x itself (each element read before written).
        for (; i + W <= C; i += W) {
            const T t = V::add(V::load(x + i), V::load(residual + i));
            V::store(out + i, t);
            s0 = V::add(s0, t);
        }
        if (i < C) {
            const int t = int(C - i);
            const T v = V::add(V::load_partial(x + i, t), V::load_partial(residual + i, t));
            V::store_partial(out + i, v, t);
            s1 = V::add(s1, v);
        }
        src = out;
    } else {
        for (; i + 2 * W <= C; i += 2 * W) {
            s0 = V::add(s0, V::load(x + i));
            s1 = V::add(s1, V::load(x + i + W));
        }
        for (; i + W <= C; i += W) s0 = V::add(s0, V::load(x + i));
        if (i < C) s1 = V::add(s1, V::load_partial(x + i, int(C - i)));
    }
    const float mean = V::reduce_add(V::add(s0, s1)) / float(C);
    const T mv = V::set1(mean);
    T q0 = V::zero(), q1 = V::zero();
    i = 0;
    for (; i + 2 * W <= C; i += 2 * W) {
        const T d0 = V::sub(V::load(src + i), mv);
        const T d1 = V::sub(V::load(src + i + W), mv);
        q0 = V::fmadd(d0, d0, q0);
        q1 = V::fmadd(d1, d1, q1);
    }
    for (; i + W <= C; i += W) {
        const T d = V::sub(V::load(src + i), mv);
        q0 = V::fmadd(d, d, q0);
    }
    if (i < C) {
        // Masked lanes load 0 and would add mean^2: keep only the first t differences.
        const int t = int(C - i);
        const T d = V::first_lanes(V::sub(V::load_partial(src + i, t), mv), t);
        q1 = V::fmadd(d, d, q1);
    }
    const float var = std::max(V::reduce_add(V::add(q0, q1)) / float(C), 0.0f);
    const float rstd = 1.0f / std::sqrt(var + eps);
    const T a = V::set1(rstd);
    i = 0;
    for (; i + W <= C; i += W) {
        const T t = V::mul(V::sub(V::load(src + i), mv), a);
        V::store(out + i, V::fmadd(t, V::load(gamma + i), V::load(beta + i)));
    }
    if (i < C) {
        const int t = int(C - i);
        const T d = V::mul(V::sub(V::load_partial(src + i, t), mv), a);
        V::store_partial(out + i, V::fmadd(d, V::load_partial(gamma + i, t), V::load_partial(beta + i, t)), t);
    }
}

// Max pooling of output rows [oh_begin, oh_end) over an NHWC map; taps outside the map are
// skipped, which equals padding with -inf. The caller guarantees every window has a valid tap.
template <class V>
void max_pool_rows(const float* in, int H, int W, int C, int k, int stride, int pad, int OW, int oh_begin,
                   int oh_end, float* out) {
    using T = typename V::T;
    constexpr int VW = V::kWidth;
    for (int oh = oh_begin; oh < oh_end; ++oh) {
        const int h0 = std::max(0, oh * stride - pad), h1 = std::min(H, oh * stride - pad + k);
        for (int ow = 0; ow < OW; ++ow) {
            const int w0 = std::max(0, ow * stride - pad), w1 = std::min(W, ow * stride - pad + k);
            float* o = out + (int64_t(oh) * OW + ow) * C;
            int c = 0;
            // Four vectors of channels at a time keep four independent max chains.
            for (; c + 4 * VW <= C; c += 4 * VW) {
                T m0 = V::set1(-INFINITY), m1 = m0, m2 = m0, m3 = m0;
                for (int h = h0; h < h1; ++h)
                    for (int w = w0; w < w1; ++w) {
                        const float* p = in + (int64_t(h) * W + w) * C + c;
                        m0 = V::max(m0, V::load(p));
                        m1 = V::max(m1, V::load(p + VW));
                        m2 = V::max(m2, V::load(p + 2 * VW));
                        m3 = V::max(m3, V::load(p + 3 * VW));
                    }
                V::store(o + c, m0);
                V::store(o + c + VW, m1);
                V::store(o + c + 2 * VW, m2);
                V::store(o + c + 3 * VW, m3);
            }
            for (; c < C; c += VW) {
                const int t = std::min(VW, C - c);
                T m = V::set1(-INFINITY);
                for (int h = h0; h < h1; ++h)
                    for (int w = w0; w < w1; ++w)
                        m = V::max(m, V::load_partial(in + (int64_t(h) * W + w) * C + c, t));
                V::store_partial(o + c, m, t);
            }
        }
    }
}

// Channel means of an NHWC map for channels [c_begin, c_end): float sums in pixel order, then
// one division, as PyTorch's channels-last adaptive average pool does.
template <class V>
void avg_pool_channels(const float* in, int64_t pixels, int C, int c_begin, int c_end, float* out) {
    using T = typename V::T;
    constexpr int VW = V::kWidth;
    const T div = V::set1(float(pixels));
    int c = c_begin;
    for (; c + 4 * VW <= c_end; c += 4 * VW) {
        T s0 = V::zero(), s1 = s0, s2 = s0, s3 = s0;
        for (int64_t p = 0; p < pixels; ++p) {
            const float* q = in + p * C + c;
            s0 = V::add(s0, V::load(q));
            s1 = V::add(s1, V::load(q + VW));
            s2 = V::add(s2, V::load(q + 2 * VW));
            s3 = V::add(s3, V::load(q + 3 * VW));
        }
        V::store(out + c, V::div(s0, div));
        V::store(out + c + VW, V::div(s1, div));
        V::store(out + c + 2 * VW, V::div(s2, div));
        V::store(out + c + 3 * VW, V::div(s3, div));
    }
    for (; c < c_end; c += VW) {
        const int t = std::min(VW, c_end - c);
        T s = V::zero();
        for (int64_t p = 0; p < pixels; ++p) s = V::add(s, V::load_partial(in + p * C + c, t));
        V::store_partial(out + c, V::div(s, div), t);
    }
}

}  // namespace x86
}  // namespace exot
