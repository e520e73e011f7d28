// im2col / col2im for channel-last maps, the data movement around convolution-as-GEMM.
//
// The column matrix has one row per output pixel (oy, ox) and kh*kw*cin columns ordered
// (ky, kx, ci): in NHWC the kw*cin values of one kernel row are contiguous in the input, so
// each (pixel, ky) segment is a single copy (zeros where it hangs over the padding).
#pragma once

#include <cstdint>

namespace exot {

struct Int8Code;

struct Im2colGeometry {
    int H, W, cin;        // input extent
    int kh, kw, stride, pad;
    int Ho, Wo;           // output extent
    // Channel block of the column order: 0 (or cin) gives (ky, kx, ci); a divisor cb of cin
    // gives (ci / cb, ky, kx, ci % cb), the order in which oneDNN's blocked convolutions sum.
    int cblock = 0;
    int64_t cols() const { return static_cast<int64_t>(kh) * kw * cin; }
    bool blocked() const { return cblock > 0 && cblock < cin; }
};

// cols[(oy*Wo + ox) * cols() + (ky*kw + kx)*cin + ci] = in[iy, ix, ci] or 0 outside; with a
// channel block cb: column ((ci/cb * kh + ky)*kw + kx)*cb + ci%cb instead.
// Parallel over output rows on current_pool().
void im2col_nhwc(const Im2colGeometry& g, const float* in, float* cols);

// Rows [p0, p0 + count) of the same matrix (output pixels in raster order) into dst with row
// stride ld, on the calling thread: the row generator of the implicit GEMM.
void im2col_rows_nhwc(const Im2colGeometry& g, const float* in, int64_t p0, int64_t count, float* dst, int64_t ld);

// The adjoint: dx[iy, ix, ci] = sum of every column entry that im2col would have read from
// (iy, ix, ci); the (ky, kx, ci) column order only. dx is overwritten. Parallel over input rows
// (each thread owns its rows, so the accumulation needs no atomics).
void col2im_nhwc(const Im2colGeometry& g, const float* cols, float* dx);

// Rows of a strided 1x1 convolution: dst[(oy*Wo + ox) * cin + ci] = in[oy*s, ox*s, ci].
void gather_strided_pixels(const Im2colGeometry& g, const float* in, float* dst);
// Rows [p0, p0 + count) of it into dst with row stride ld, on the calling thread.
void gather_strided_rows(const Im2colGeometry& g, const float* in, int64_t p0, int64_t count, float* dst, int64_t ld);

// The input with its zero border, [H + 2*pad, W + 2*pad, cin] (the direct convolution reads
// its kernel windows from it without bounds checks). Parallel over rows on current_pool().
void pad_nhwc(const Im2colGeometry& g, const float* in, float* padded);
// The same in bf16, rounded as bf16_convert_rows rounds the staged rows of the bf16 GEMM.
void pad_nhwc_bf16(const Im2colGeometry& g, const float* in, uint16_t* padded);
// The same as uint8 codes of one Int8Code (gemm_int8.h), the border the code's zero point.
void pad_nhwc_u8(const Im2colGeometry& g, const float* in, const Int8Code& code, uint8_t* padded);
inline int64_t padded_floats(const Im2colGeometry& g) {
    return static_cast<int64_t>(g.H + 2 * g.pad) * (g.W + 2 * g.pad) * g.cin;
}

}  // namespace exot
