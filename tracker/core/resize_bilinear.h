// Bilinear resize that reproduces OpenCV 4.6's cv::resize(..., INTER_LINEAR) bit for bit, so
// crops match the upstream tracker without linking OpenCV:
//  * 8-bit images use OpenCV's fixed-point scheme (11-bit coefficients, the vertical pass
//    pre-shifts each horizontal sum by 4 and keeps the high half of the product);
//  * float64 (the crop's padding mask) uses float coefficients and double sums;
//  * an exact 2x downscale in both axes becomes OpenCV's "area fast" 2x2 average, as
//    cv::resize does; equal sizes are a plain copy.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>

namespace exot {

// Supplies source row y (src_w * channels elements): either a pointer into existing memory
// or `scratch` (room for one row) after filling it. Lets a crop that overlaps the frame
// border be resized without materialising the padded crop.
template <typename T>
using RowFetch = std::function<const T*(int y, T* scratch)>;

// channels in 1..4. Output rows are contiguous (dst_w * channels elements).
void resize_bilinear_u8(const RowFetch<uint8_t>& src, int src_w, int src_h, int channels,
                        uint8_t* dst, int dst_w, int dst_h);
void resize_bilinear_f64(const RowFetch<double>& src, int src_w, int src_h, int channels,
                         double* dst, int dst_w, int dst_h);

// Plain buffers; strides in elements (bytes for uint8_t).
void resize_bilinear_u8(const uint8_t* src, int src_w, int src_h, size_t src_stride, int channels,
                        uint8_t* dst, int dst_w, int dst_h, size_t dst_stride);
void resize_bilinear_f64(const double* src, int src_w, int src_h, size_t src_stride, int channels,
                         double* dst, int dst_w, int dst_h, size_t dst_stride);

}  // namespace exot
