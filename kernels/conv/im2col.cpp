#include "kernels/conv/im2col.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "engine/thread_pool.h"
#include "kernels/gemm/gemm_bf16.h"
#include "kernels/gemm/gemm_int8.h"

namespace exot {
namespace {

// Rows per parallel chunk so a chunk moves at least ~16K floats (below that the hand-off to
// the other thread costs more than the copy).
int64_t min_rows(int64_t floats_per_row) {
    return std::max<int64_t>(1, 16384 / std::max<int64_t>(1, floats_per_row));
}

// One column-matrix row: output pixel (oy, ox).
void im2col_pixel(const Im2colGeometry& g, const float* in, int oy, int ox, float* row) {
    const int64_t seg = static_cast<int64_t>(g.kw) * g.cin;   // one kernel row
    const int ix0 = ox * g.stride - g.pad;
    // Kernel columns kx in [kx_lo, kx_hi) land inside the image.
    const int kx_lo = std::max(0, -ix0);
    const int kx_hi = std::min(g.kw, g.W - ix0);
    for (int ky = 0; ky < g.kh; ++ky) {
        float* d = row + ky * seg;
        const int iy = oy * g.stride - g.pad + ky;
        if (iy < 0 || iy >= g.H || kx_lo >= kx_hi) {
            std::memset(d, 0, static_cast<size_t>(seg) * sizeof(float));
            continue;
        }
        if (kx_lo > 0) std::memset(d, 0, static_cast<size_t>(kx_lo) * g.cin * sizeof(float));
        std::memcpy(d + static_cast<int64_t>(kx_lo) * g.cin, in + (static_cast<int64_t>(iy) * g.W + ix0 + kx_lo) * g.cin,
                    static_cast<size_t>(kx_hi - kx_lo) * g.cin * sizeof(float));
        if (kx_hi < g.kw)
            std::memset(d + static_cast<int64_t>(kx_hi) * g.cin, 0,
                        static_cast<size_t>(g.kw - kx_hi) * g.cin * sizeof(float));
    }
}

// The same row in the channel-blocked order (ci/cb, ky, kx, ci%cb).
void im2col_pixel_blocked(const Im2colGeometry& g, const float* in, int oy, int ox, float* row) {
    const int cb = g.cblock, taps = g.kh * g.kw, blocks = g.cin / g.cblock;
    const size_t bytes = static_cast<size_t>(cb) * sizeof(float);
    for (int ky = 0; ky < g.kh; ++ky) {
        const int iy = oy * g.stride - g.pad + ky;
        for (int kx = 0; kx < g.kw; ++kx) {
            const int ix = ox * g.stride - g.pad + kx;
            float* d = row + static_cast<int64_t>(ky * g.kw + kx) * cb;
            if (iy < 0 || iy >= g.H || ix < 0 || ix >= g.W) {
                for (int b = 0; b < blocks; ++b) std::memset(d + static_cast<int64_t>(b) * taps * cb, 0, bytes);
                continue;
            }
            const float* s = in + (static_cast<int64_t>(iy) * g.W + ix) * g.cin;
            if (cb == 16) {   // oneDNN's block: a constant-size copy the compiler inlines
                for (int b = 0; b < blocks; ++b) std::memcpy(d + static_cast<int64_t>(b) * taps * 16, s + b * 16, 64);
            } else {
                for (int b = 0; b < blocks; ++b) std::memcpy(d + static_cast<int64_t>(b) * taps * cb, s + b * cb, bytes);
            }
        }
    }
}

}  // namespace

void im2col_rows_nhwc(const Im2colGeometry& g, const float* in, int64_t p0, int64_t count, float* dst, int64_t ld) {
    int oy = static_cast<int>(p0 / g.Wo), ox = static_cast<int>(p0 % g.Wo);
    const bool blocked = g.blocked();
    if (blocked && g.cin % g.cblock != 0) throw std::invalid_argument("im2col: channel block does not divide cin");
    for (int64_t i = 0; i < count; ++i) {
        if (blocked) im2col_pixel_blocked(g, in, oy, ox, dst + i * ld);
        else im2col_pixel(g, in, oy, ox, dst + i * ld);
        if (++ox == g.Wo) {
            ox = 0;
            ++oy;
        }
    }
}

void im2col_nhwc(const Im2colGeometry& g, const float* in, float* cols) {
    const int64_t K = g.cols();
    parallel_range(g.Ho, min_rows(static_cast<int64_t>(g.Wo) * K), [&](int64_t oy0, int64_t oy1) {
        im2col_rows_nhwc(g, in, oy0 * g.Wo, (oy1 - oy0) * g.Wo, cols + oy0 * g.Wo * K, K);
    });
}

void col2im_nhwc(const Im2colGeometry& g, const float* cols, float* dx) {
    if (g.blocked()) throw std::invalid_argument("col2im_nhwc: the channel-blocked column order is not supported");
    const int64_t K = g.cols();
    const int cin = g.cin;
    parallel_range(g.H, min_rows(static_cast<int64_t>(g.W) * cin * g.kh * g.kw / std::max(1, g.stride * g.stride)),
                   [&](int64_t iy0, int64_t iy1) {
        for (int64_t iy = iy0; iy < iy1; ++iy) {
            float* drow = dx + iy * g.W * cin;
            std::memset(drow, 0, static_cast<size_t>(g.W) * cin * sizeof(float));
            for (int ky = 0; ky < g.kh; ++ky) {
                // Output rows oy with oy*stride - pad + ky == iy.
                const int t = static_cast<int>(iy) + g.pad - ky;
                if (t < 0 || t % g.stride != 0) continue;
                const int oy = t / g.stride;
                if (oy >= g.Ho) continue;
                for (int ox = 0; ox < g.Wo; ++ox) {
                    const float* crow = cols + (static_cast<int64_t>(oy) * g.Wo + ox) * K + ky * g.kw * cin;
                    const int ix0 = ox * g.stride - g.pad;
                    const int kx_lo = std::max(0, -ix0);
                    const int kx_hi = std::min(g.kw, g.W - ix0);
                    for (int kx = kx_lo; kx < kx_hi; ++kx) {
                        float* d = drow + static_cast<int64_t>(ix0 + kx) * cin;
                        const float* s = crow + kx * cin;
                        for (int c = 0; c < cin; ++c) d[c] += s[c];
                    }
                }
            }
        }
    });
}

void gather_strided_rows(const Im2colGeometry& g, const float* in, int64_t p0, int64_t count, float* dst, int64_t ld) {
    const int cin = g.cin;
    int oy = static_cast<int>(p0 / g.Wo), ox = static_cast<int>(p0 % g.Wo);
    for (int64_t i = 0; i < count; ++i) {
        float* d = dst + i * ld;
        const int64_t iy = static_cast<int64_t>(oy) * g.stride - g.pad;
        const int64_t ix = static_cast<int64_t>(ox) * g.stride - g.pad;
        if (iy < 0 || iy >= g.H || ix < 0 || ix >= g.W) std::memset(d, 0, static_cast<size_t>(cin) * sizeof(float));
        else std::memcpy(d, in + (iy * g.W + ix) * cin, static_cast<size_t>(cin) * sizeof(float));
        if (++ox == g.Wo) {
            ox = 0;
            ++oy;
        }
    }
}

void gather_strided_pixels(const Im2colGeometry& g, const float* in, float* dst) {
    parallel_range(g.Ho, min_rows(static_cast<int64_t>(g.Wo) * g.cin), [&](int64_t oy0, int64_t oy1) {
        gather_strided_rows(g, in, oy0 * g.Wo, (oy1 - oy0) * g.Wo, dst + oy0 * g.Wo * g.cin, g.cin);
    });
}

namespace {

// The padded rows of pad_nhwc*: the border `zero`, the interior written by copy(src, dst, n).
template <typename T, typename Copy>
void pad_rows(const Im2colGeometry& g, const float* in, T* padded, Copy copy, T zero = T{0}) {
    const int Hp = g.H + 2 * g.pad, Wp = g.W + 2 * g.pad;
    const int64_t row = static_cast<int64_t>(Wp) * g.cin, border = static_cast<int64_t>(g.pad) * g.cin;
    const int64_t interior = static_cast<int64_t>(g.W) * g.cin;
    parallel_range(Hp, min_rows(row), [&](int64_t y0, int64_t y1) {
        for (int64_t y = y0; y < y1; ++y) {
            T* d = padded + y * row;
            const int64_t iy = y - g.pad;
            if (iy < 0 || iy >= g.H) {
                std::fill(d, d + row, zero);
                continue;
            }
            std::fill(d, d + border, zero);
            copy(in + iy * interior, d + border, interior);
            std::fill(d + border + interior, d + row, zero);
        }
    });
}

}  // namespace

void pad_nhwc(const Im2colGeometry& g, const float* in, float* padded) {
    pad_rows(g, in, padded, [](const float* s, float* d, int64_t n) {
        std::memcpy(d, s, static_cast<size_t>(n) * sizeof(float));
    });
}

void pad_nhwc_u8(const Im2colGeometry& g, const float* in, const Int8Code& code, uint8_t* padded) {
    pad_rows(g, in, padded, [&](const float* s, uint8_t* d, int64_t n) { int8_quantize_with(code, s, n, d); },
             static_cast<uint8_t>(code.zero));
}

void pad_nhwc_bf16(const Im2colGeometry& g, const float* in, uint16_t* padded) {
    pad_rows(g, in, padded, [](const float* s, uint16_t* d, int64_t n) { bf16_convert_rows(s, n, 1, n, d, n); });
}

}  // namespace exot
