// im2col / col2im for channel-last maps, the data movement around convolution-as-GEMM.
//
// The column matrix has one row per output pixel (oy, ox) and kh*kw*cin columns ordered
// (ky, kx, ci): in NHWC the kw*cin values of one kernel row are contiguous in the input, so
// each (pixel, ky) segment is a single copy (zeros where it hangs over the padding).
#pragma once

#include <cstdint>

namespace exot {

struct Im2colGeometry {
    int H, W, cin;        // input extent
    int kh, kw, stride, pad;
    int Ho, Wo;           // output extent
    int64_t cols() const { return static_cast<int64_t>(kh) * kw * cin; }
};

// cols[(oy*Wo + ox) * cols() + (ky*kw + kx)*cin + ci] = in[iy, ix, ci] or 0 outside.
// Parallel over output rows on global_pool().
void im2col_nhwc(const Im2colGeometry& g, const float* in, float* cols);

// The adjoint: dx[iy, ix, ci] = sum of every column entry that im2col would have read from
// (iy, ix, ci). dx is overwritten. Parallel over input rows (each thread owns its rows, so the
// accumulation needs no atomics).
void col2im_nhwc(const Im2colGeometry& g, const float* cols, float* dx);

// Rows of a strided 1x1 convolution: dst[(oy*Wo + ox) * cin + ci] = in[oy*s, ox*s, ci].
void gather_strided_pixels(const Im2colGeometry& g, const float* in, float* dst);

}  // namespace exot
