#include "kernels/conv/conv2d.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "kernels/conv/conv2d_int8.h"
#include "kernels/conv/im2col.h"
#include "kernels/conv/winograd.h"
#include "kernels/gemm/gemm_int8.h"

namespace exot {

int conv_out_size(int in, int k, int stride, int pad) {
    if (in <= 0 || k <= 0 || stride <= 0 || pad < 0)
        throw std::invalid_argument("conv_out_size: non-positive extent, kernel or stride, or negative pad");
    const int span = in + 2 * pad - k;
    if (span < 0)
        throw std::invalid_argument("conv_out_size: kernel " + std::to_string(k) + " larger than padded input " +
                                    std::to_string(in + 2 * pad));
    return span / stride + 1;
}

void check_conv_shape(const Conv2dShape& s, const char* what) {
    if (s.cin <= 0 || s.cout <= 0 || s.kh <= 0 || s.kw <= 0 || s.stride <= 0 || s.pad < 0)
        throw std::invalid_argument(std::string(what) + ": invalid convolution shape");
}

int64_t checked_conv_k(const Conv2dShape& s, const float* w_oihw, const char* what) {
    check_conv_shape(s, what);
    if (!w_oihw) throw std::invalid_argument(std::string(what) + ": null weights");
    return static_cast<int64_t>(s.kh) * s.kw * s.cin;
}

namespace {

Im2colGeometry geometry(const Conv2dShape& s, int H, int W, int cblock = 0) {
    return Im2colGeometry{H, W, s.cin, s.kh, s.kw, s.stride, s.pad,
                          conv_out_size(H, s.kh, s.stride, s.pad), conv_out_size(W, s.kw, s.stride, s.pad), cblock};
}

bool is_pointwise(const Conv2dShape& s) { return s.kh == 1 && s.kw == 1 && s.pad == 0; }

// How the GEMM gets its A rows (output pixels x kh*kw*cin).
enum class ConvPath {
    Direct,         // 1x1 stride 1: the input is A
    Taps,           // kxk over cin = 16n: read per kernel tap from a zero-padded copy of the input
    Generated,      // rows generated per GEMM task (implicit GEMM), no scratch
    Materialised,   // im2col / gather into scratch first, then the GEMM
};

// Generated rows live in a per-thread block of about 168 rows x K; up to K ~ 1280 that block
// stays in L2 and saves the column matrix's round trip through memory (the stem's is 15 MB).
// Larger K (few output pixels, e.g. 3x3 over 256+ channels) materialises: its column matrix
// is small and a task's block would no longer fit.
constexpr int64_t kGeneratedMaxK = 1280;

// The tap path needs segments of 16+ channels, and a pixel stride that does not put the 14
// rows of a tile into one L1 set (4 KiB multiples). bf16 weights stage their A rows in bf16
// and so keep the row paths. Measured in the search graph (2 threads), the tap path is
// 10-15% faster than generated or materialised rows from 128 channels up (layer2, layer3,
// corner head) but 10% slower at 64 (layer1's 80x80 maps, where the padded copy costs more
// than the row generation it saves), so it starts at 128. With bf16 weights the copy is half
// as large and the rows it replaces cost a conversion pass more: there the tap path was 7%
// faster at 64 channels too.
constexpr int kTapsMinChannels = 128;
constexpr int kTapsMinChannelsBf16 = 64;

// A few channels (the 7x7 stem over RGB): a segment is a whole kernel row instead, kw * cin
// contiguous values of the padded input (21 for the stem) in the (ky, kx, ci) K order. fp32
// only: the bf16 kernel reads pairs, and 21 is odd.
bool kernel_row_segments(const Conv2dShape& s) { return s.cin < 16; }

bool taps_fit(const Conv2dShape& s, bool bf16) {
    if (is_pointwise(s) || (static_cast<int64_t>(s.stride) * s.cin * sizeof(float)) % 4096 == 0) return false;
    if (kernel_row_segments(s)) return !bf16;
    return s.cin % 16 == 0 && s.cin >= (bf16 ? kTapsMinChannelsBf16 : kTapsMinChannels);
}

ConvPath row_path(const Conv2dShape& s) {
    if (is_pointwise(s) && s.stride == 1) return ConvPath::Direct;
    const int64_t K = static_cast<int64_t>(s.kh) * s.kw * s.cin;
    return K <= kGeneratedMaxK ? ConvPath::Generated : ConvPath::Materialised;
}

// bf16 weights take the tap path too (from a bf16 copy of the padded input) when the
// AVX512_BF16 kernel runs; the portable bf16 kernel keeps the staged rows. int8 layers take it
// from a uint8 copy coded with one scale (conv2d_int8.h says which and why); the others have
// their rows quantised as the GEMM stages them.
ConvPath conv_path(const Conv2dLayer& c) {
    if (c.w.int8()) return int8_tap_path(c.s) ? ConvPath::Taps : row_path(c.s);
    if (c.w.bf16() ? bf16_available() && taps_fit(c.s, true) : taps_fit(c.s, false)) return ConvPath::Taps;
    return row_path(c.s);
}

// Segment length of the tap path: the K order's channel block (16 in oneDNN's order), or
// else the largest power of two up to 256 dividing cin (whole taps when cin <= 256).
int64_t tap_segment(const Conv2dLayer& c) {
    if (kernel_row_segments(c.s)) return static_cast<int64_t>(c.s.kw) * c.s.cin;
    if (c.cblock > 0) return c.cblock;
    int64_t seg = 256;
    while (c.s.cin % seg != 0) seg /= 2;
    return seg;
}

// Offset of every K segment from a tile's first input pixel, in the packed weights' K order:
// (ci / cblock, ky, kx, ci % cblock) or (ky, kx, ci); or one per kernel row.
void tap_segment_offsets(const Conv2dLayer& c, int Wp, int64_t seg, std::vector<int64_t>& out) {
    out.clear();
    if (kernel_row_segments(c.s)) {
        for (int ky = 0; ky < c.s.kh; ++ky) out.push_back(static_cast<int64_t>(ky) * Wp * c.s.cin);
        return;
    }
    const int taps = c.s.kh * c.s.kw;
    auto tap_offset = [&](int t) { return (static_cast<int64_t>(t / c.s.kw) * Wp + t % c.s.kw) * c.s.cin; };
    if (c.cblock > 0) {
        for (int64_t g = 0; g < c.s.cin / c.cblock; ++g)
            for (int t = 0; t < taps; ++t) out.push_back(tap_offset(t) + g * c.cblock);
    } else {
        for (int t = 0; t < taps; ++t)
            for (int64_t j = 0; j < c.s.cin / seg; ++j) out.push_back(tap_offset(t) + j * seg);
    }
}

}  // namespace

std::vector<float> conv_weight_matrix(const Conv2dShape& s, const float* w_oihw, const float* scale, int cblock) {
    const int64_t K = static_cast<int64_t>(s.kh) * s.kw * s.cin;
    const bool blocked = cblock > 0 && cblock < s.cin;
    if (blocked && s.cin % cblock != 0) throw std::invalid_argument("conv_weight_matrix: channel block does not divide cin");
    std::vector<float> m(static_cast<size_t>(s.cout * K));
    for (int o = 0; o < s.cout; ++o) {
        const float f = scale ? scale[o] : 1.f;
        for (int ci = 0; ci < s.cin; ++ci)
            for (int ky = 0; ky < s.kh; ++ky)
                for (int kx = 0; kx < s.kw; ++kx) {
                    const int64_t col = blocked ? ((static_cast<int64_t>(ci / cblock) * s.kh + ky) * s.kw + kx) * cblock + ci % cblock
                                                : static_cast<int64_t>(ky * s.kw + kx) * s.cin + ci;
                    m[static_cast<size_t>(o * K + col)] =
                        f * w_oihw[((static_cast<int64_t>(o) * s.cin + ci) * s.kh + ky) * s.kw + kx];
                }
    }
    return m;
}

Conv2dLayer make_conv2d(const Conv2dShape& s, const float* w_oihw, const float* bias_or_null,
                        const float* bn_scale_or_null, const float* bn_shift_or_null) {
    const int64_t K = checked_conv_k(s, w_oihw, "make_conv2d");
    const std::vector<float> m = conv_weight_matrix(s, w_oihw, bn_scale_or_null);
    Conv2dLayer c;
    c.s = s;
    c.w = pack_weights(m.data(), s.cout, K, K);
    if (bias_or_null || bn_shift_or_null) {
        c.bias.resize(static_cast<size_t>(s.cout));
        for (int o = 0; o < s.cout; ++o) {
            const float b = bias_or_null ? bias_or_null[o] : 0.f;
            const float sc = bn_scale_or_null ? bn_scale_or_null[o] : 1.f;
            c.bias[static_cast<size_t>(o)] = b * sc + (bn_shift_or_null ? bn_shift_or_null[o] : 0.f);
        }
    }
    return c;
}

Conv2dLayer make_conv2d_onednn_order(const Conv2dShape& s, const float* w_oihw, const float* bias_or_null,
                                     const float* bn_scale_or_null, const float* bn_shift_or_null) {
    const int64_t K = checked_conv_k(s, w_oihw, "make_conv2d_onednn_order");
    Conv2dLayer c;
    c.s = s;
    c.cblock = s.kh * s.kw > 1 && s.cin % 16 == 0 ? 16 : 0;
    c.onednn_blocks = true;
    std::vector<float> m = conv_weight_matrix(s, w_oihw, nullptr, c.cblock);
    if (bias_or_null && is_pointwise(s)) {
        std::vector<float> mb(static_cast<size_t>(s.cout * (K + 1)));
        for (int o = 0; o < s.cout; ++o) {
            mb[static_cast<size_t>(o * (K + 1))] = bias_or_null[o];
            std::copy(m.begin() + o * K, m.begin() + (o + 1) * K, mb.begin() + o * (K + 1) + 1);
        }
        c.w = pack_weights(mb.data(), s.cout, K + 1, K + 1);
        c.bias_row = true;
    } else {
        c.w = pack_weights(m.data(), s.cout, K, K);
        if (bias_or_null) c.bias.assign(bias_or_null, bias_or_null + s.cout);
    }
    if (bn_scale_or_null || bn_shift_or_null) {
        c.bn_scale.assign(static_cast<size_t>(s.cout), 1.f);
        c.bn_shift.assign(static_cast<size_t>(s.cout), 0.f);
        if (bn_scale_or_null) c.bn_scale.assign(bn_scale_or_null, bn_scale_or_null + s.cout);
        if (bn_shift_or_null) c.bn_shift.assign(bn_shift_or_null, bn_shift_or_null + s.cout);
    }
    return c;
}

int onednn_1x1_k_block(int cin, int cout, int Ho, int Wo) {
    if (cin <= 0 || cout <= 0 || Ho <= 0 || Wo <= 0) throw std::invalid_argument("onednn_1x1_k_block: non-positive size");
    const int os = Ho * Wo;
    // The kernel's register blocking over output pixels (only the aliasing rule below uses it).
    int max_regs = 9, min_regs = 6;
    if (cout > 128 && cout < 256 && Ho > 10 && Ho < 28) {
        max_regs = 6;
        min_regs = 5;
    }
    int ur = 1;
    for (int u = max_regs; u >= min_regs; --u)
        if ((Ho >= 14 && Ho % u == 0) || (Ho < 14 && os % u == 0)) {
            ur = u;
            break;
        }
    if (ur == 1) {
        ur = std::min(max_regs, os);
        int tail = os % max_regs;
        for (int u = max_regs; u >= min_regs; --u) {
            const int t = os % u;
            if (t > tail || t == 0) {
                ur = u;
                tail = t;
                if (t == 0) break;
            }
        }
    }
    // Channels per block, by the output height and the number of output channels.
    int block = (cout <= 256 && Ho > 10 && Ho < 28) ? 80 : (Ho > 10 ? 512 : 256);
    block = std::min(block, cin);
    // Fewer channels when the block's input rows would alias in one 64 KiB way of a 16-way L2
    // more than 7 times.
    constexpr int kWay = 16384, kMaxHits = 7, kSimd = 16;
    if (static_cast<int64_t>(os) * block > static_cast<int64_t>(kWay) * kMaxHits) {
        const int64_t span = static_cast<int64_t>(os) * (block / kSimd), step = kWay / kSimd;
        for (int start = 0; start < ur; ++start) {
            int hits = 0;
            for (int64_t off = start; off < span; off += step) {
                if (off % os >= ur || ++hits < kMaxHits) continue;
                block = std::min<int>(block, kSimd * std::max<int64_t>(1, (off + step) / os));
                break;
            }
        }
    }
    return block;
}

namespace {

// The GEMM epilogue of a convolution, without residual and relu: bias, the batch norm after
// the sum, and oneDNN's K blocks.
GemmEpilogue conv_epilogue(const Conv2dLayer& c, const Im2colGeometry& g) {
    GemmEpilogue ep;
    ep.bias = c.bias.empty() ? nullptr : c.bias.data();
    ep.ldr = c.s.cout;
    if (!c.bn_scale.empty()) {
        ep.post_scale = c.bn_scale.data();
        ep.post_shift = c.bn_shift.data();
    }
    if (c.onednn_blocks)
        ep.k_block = is_pointwise(c.s) ? onednn_1x1_k_block(c.s.cin, c.s.cout, g.Ho, g.Wo)
                                       : (c.cblock > 0 ? static_cast<int64_t>(c.s.kh) * c.s.kw * c.cblock : g.cols());
    if (c.bias_row) ep.k_first = ep.k_block + 1;   // the bias row starts the first block
    return ep;
}

}  // namespace

bool use_winograd(Conv2dLayer& c, int m) {
    if (!winograd_fits(c.s) || c.s.cin < kWinogradMinChannels || c.s.cout < kWinogradMinChannels) return false;
    c.winograd = make_winograd(c, m);
    return true;
}

bool winograd_selected(const Conv2dLayer& c, int H, int W) {
    // At least a few tiles' worth of output: below that the three passes cost more than they save.
    return c.winograd && static_cast<int64_t>(H) * W >= 16;
}

double conv2d_executed_macs(const Conv2dLayer& c, int H, int W) {
    const int Ho = conv_out_size(H, c.s.kh, c.s.stride, c.s.pad), Wo = conv_out_size(W, c.s.kw, c.s.stride, c.s.pad);
    if (winograd_selected(c, H, W)) {
        const int m = c.winograd->m;
        const double tiles = double((Ho + m - 1) / m) * double((Wo + m - 1) / m);
        return double(c.winograd->points()) * tiles * c.s.cin * c.s.cout;
    }
    return double(Ho) * Wo * c.s.cout * c.s.cin * c.s.kh * c.s.kw;
}

bool conv2d_residual_may_be_output(const Conv2dLayer& c, int H, int W) {
    if (c.w.empty()) return false;
    if (winograd_selected(c, H, W)) return true;   // each pixel's residual is read just before it is written
    GemmEpilogue ep = conv_epilogue(c, geometry(c.s, H, W, c.cblock));
    static const float probe = 0.f;
    ep.residual = &probe;
    return gemm_residual_may_be_output(c.w, ep, c.s.cout);
}

size_t conv2d_scratch_floats(const Conv2dLayer& c, int H, int W) {
    const Im2colGeometry g = geometry(c.s, H, W);
    // Enough for either path of a layer that may still be converted to bf16 after planning.
    size_t need = taps_fit(c.s, false) || taps_fit(c.s, true) ? static_cast<size_t>(padded_floats(g)) : 0;
    if (c.w.int8() && int8_tap_path(c.s)) need = std::max(need, static_cast<size_t>(padded_floats(g) + 3) / 4);
    if (row_path(c.s) == ConvPath::Materialised)
        need = std::max(need, static_cast<size_t>(g.Ho) * g.Wo * static_cast<size_t>(is_pointwise(c.s) ? c.s.cin : g.cols()));
    if (winograd_selected(c, H, W)) need = std::max(need, winograd_scratch_floats(*c.winograd, H, W));
    return need;
}

void conv2d_nhwc(const Conv2dLayer& c, const float* in, int H, int W, float* out, const float* residual,
                 bool relu, float* scratch) {
    if (c.w.empty()) throw std::invalid_argument("conv2d_nhwc: layer not initialised");
    if (!in || !out) throw std::invalid_argument("conv2d_nhwc: null input or output");
    if (winograd_selected(c, H, W)) {
        if (!scratch) throw std::invalid_argument("conv2d_nhwc: this convolution needs scratch");
        return winograd_conv_nhwc(*c.winograd, in, H, W, out, residual, relu, scratch);
    }
    const Im2colGeometry g = geometry(c.s, H, W, c.cblock);
    const int64_t M = static_cast<int64_t>(g.Ho) * g.Wo;
    const bool pointwise = is_pointwise(c.s);
    GemmEpilogue ep = conv_epilogue(c, g);
    ep.residual = residual;
    ep.relu = relu;
    if (c.bias_row) {
        // Rows [1, pixel's channels] against [bias; weights].
        const GemmRowFill fill = [&](int64_t m0, int64_t rows, float* dst, int64_t ld) {
            gather_strided_rows(g, in, m0, rows, dst + 1, ld);
            for (int64_t r = 0; r < rows; ++r) dst[r * ld] = 1.f;
        };
        gemm_packed_rows(M, fill, c.w, out, c.s.cout, ep);
        return;
    }
    switch (conv_path(c)) {
        case ConvPath::Direct:
            gemm_packed(M, in, c.s.cin, c.w, out, c.s.cout, ep);
            break;
        case ConvPath::Taps: {
            if (!scratch) throw std::invalid_argument("conv2d_nhwc: this convolution needs scratch");
            DirectConvA a;
            if (c.w.int8()) {
                // One code for the whole input; a quarter of the fp32 copy the scratch holds.
                const Int8Code code = int8_tensor_code(in, static_cast<int64_t>(H) * W * c.s.cin);
                uint8_t* padded = reinterpret_cast<uint8_t*>(scratch);
                pad_nhwc_u8(g, in, code, padded);
                a.in_u8 = padded;
                a.in_scale = code.scale;
                a.in_zero = code.zero;
            } else if (c.w.bf16()) {
                // Half the floats of the fp32 copy the scratch is sized for.
                uint16_t* padded = reinterpret_cast<uint16_t*>(scratch);
                pad_nhwc_bf16(g, in, padded);
                a.in_bf16 = padded;
            } else {
                pad_nhwc(g, in, scratch);
                a.in = scratch;
            }
            a.Ho = g.Ho;
            a.Wo = g.Wo;
            a.Wp = W + 2 * c.s.pad;
            a.stride = c.s.stride;
            a.cin = c.s.cin;
            a.seg_len = tap_segment(c);
            thread_local std::vector<int64_t> offsets;   // keeps its capacity across frames
            tap_segment_offsets(c, a.Wp, a.seg_len, offsets);
            a.seg_offsets = offsets.data();
            gemm_packed_direct_conv(a, c.w, out, c.s.cout, ep);
            break;
        }
        case ConvPath::Generated: {
            const GemmRowFill fill = [&](int64_t m0, int64_t rows, float* dst, int64_t ld) {
                if (pointwise) gather_strided_rows(g, in, m0, rows, dst, ld);
                else im2col_rows_nhwc(g, in, m0, rows, dst, ld);
            };
            gemm_packed_rows(M, fill, c.w, out, c.s.cout, ep);
            break;
        }
        case ConvPath::Materialised:
            if (!scratch) throw std::invalid_argument("conv2d_nhwc: this convolution needs scratch");
            if (pointwise) {
                gather_strided_pixels(g, in, scratch);
                gemm_packed(M, scratch, c.s.cin, c.w, out, c.s.cout, ep);
            } else {
                im2col_nhwc(g, in, scratch);
                gemm_packed(M, scratch, g.cols(), c.w, out, c.s.cout, ep);
            }
            break;
    }
}

void conv2d_reference_nhwc(const Conv2dShape& s, const float* w_oihw, const float* bias_or_null,
                           const float* in, int H, int W, float* out) {
    check_conv_shape(s, "conv2d_reference_nhwc");
    const int Ho = conv_out_size(H, s.kh, s.stride, s.pad), Wo = conv_out_size(W, s.kw, s.stride, s.pad);
    for (int oy = 0; oy < Ho; ++oy)
        for (int ox = 0; ox < Wo; ++ox)
            for (int o = 0; o < s.cout; ++o) {
                double acc = bias_or_null ? bias_or_null[o] : 0.0;
                for (int ky = 0; ky < s.kh; ++ky) {
                    const int iy = oy * s.stride - s.pad + ky;
                    if (iy < 0 || iy >= H) continue;
                    for (int kx = 0; kx < s.kw; ++kx) {
                        const int ix = ox * s.stride - s.pad + kx;
                        if (ix < 0 || ix >= W) continue;
                        const float* px = in + (static_cast<int64_t>(iy) * W + ix) * s.cin;
                        for (int ci = 0; ci < s.cin; ++ci)
                            acc += static_cast<double>(px[ci]) *
                                   w_oihw[((static_cast<int64_t>(o) * s.cin + ci) * s.kh + ky) * s.kw + kx];
                    }
                }
                out[(static_cast<int64_t>(oy) * Wo + ox) * s.cout + o] = static_cast<float>(acc);
            }
}

}  // namespace exot
