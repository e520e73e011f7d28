// Image: an 8-bit RGB frame as the tracker sees it (the upstream loop reads BGR with OpenCV
// and converts to RGB, so RGB is the canonical order here).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace exot {

// Interleaved RGB, row-major, stride 3*width, no padding.
struct Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;

    bool empty() const { return width <= 0 || height <= 0; }
    const uint8_t* row(int y) const { return rgb.data() + static_cast<size_t>(y) * 3 * width; }
};

// Pixel layouts accepted from callers' buffers.
enum class PixelFormat { RGB8, BGR8, RGBA8, BGRA8, GRAY8 };

int bytes_per_pixel(PixelFormat fmt);

// Copies a caller's buffer (row stride in bytes) into an RGB Image. Throws
// std::invalid_argument for a null pointer, non-positive size or a stride shorter than a row.
Image image_from_pixels(const uint8_t* pixels, int width, int height, size_t stride_bytes,
                        PixelFormat fmt);

}  // namespace exot
