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

// The largest frame any source may deliver: 2^26 pixels (8192 x 8192), far beyond any tracking
// input. Image files, video frames and callers' buffers are all held to it, so a few bytes of
// header or an absurd size can never ask for gigabytes.
constexpr long long kMaxFramePixels = 1LL << 26;

// True when width x height is positive and within kMaxFramePixels.
bool frame_size_ok(long long width, long long height);

// Pixel layouts accepted from callers' buffers.
enum class PixelFormat { RGB8, BGR8, RGBA8, BGRA8, GRAY8 };

int bytes_per_pixel(PixelFormat fmt);

// Copies a caller's buffer (row stride in bytes) into an RGB Image. Throws
// std::invalid_argument for a null pointer, non-positive size, more than kMaxFramePixels
// pixels, or a stride shorter than a row (or so long that the last row lies beyond memory).
Image image_from_pixels(const uint8_t* pixels, int width, int height, size_t stride_bytes,
                        PixelFormat fmt);

}  // namespace exot
