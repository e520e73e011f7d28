// sample_target: the square, context-padded crop around a box that the tracker feeds to the
// network, reproduced exactly from the upstream Python (see the fixtures' "Tracker
// conventions"): crop_sz = ceil(sqrt(w*h) * factor), corner by Python round(), zero padding
// with the upstream "+1" on the right/bottom edge, OpenCV bilinear resize of the crop and of
// its float64 padding mask.
#pragma once

#include <cstdint>
#include <vector>

#include "tracker/core/box.h"
#include "tracker/core/image.h"

namespace exot {

// Where the crop window lies in the frame, in frame pixels. The pads are upstream's
// x1_pad, y1_pad, x2_pad, y2_pad: pad_right/pad_bottom include the "+1", so a window that
// reaches the right (bottom) frame edge drops the last frame column (row) and pads one more.
struct CropGeometry {
    int crop_size = 0;  // side of the window
    int x1 = 0, y1 = 0; // top-left corner (may be negative or beyond the frame)
    int pad_left = 0, pad_top = 0, pad_right = 0, pad_bottom = 0;
};

struct Crop {
    int size = 0;               // output side (out_size)
    std::vector<uint8_t> rgb;   // [size, size, 3], RGB
    std::vector<uint8_t> mask;  // [size, size], 1 = padding
    double resize_factor = 0;   // size / crop_size
    CropGeometry geometry;
};

// Throws std::invalid_argument for a non-finite box, w or h <= 0, a non-positive factor or
// out_size, an empty image, or a window too large to sample (side > 131072 px). A window
// with no frame pixel in it yields an all-black, all-padding crop (upstream's numpy slicing
// is undefined there).
Crop sample_target(const Image& image, const Box& box, double factor, int out_size);
// Same, reusing `out`'s buffers.
void sample_target(const Image& image, const Box& box, double factor, int out_size, Crop& out);

}  // namespace exot
