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

// Decodes a PNG, JPEG or BMP file. Grayscale is expanded to RGB and alpha is dropped;
// 16-bit PNG samples are reduced to their high byte (as OpenCV's IMREAD_COLOR does).
// Throws std::runtime_error("<path>: <reason>") when the file is missing, empty, undecodable,
// or claims more than 2^26 pixels (8192 x 8192; checked from the header, before decoding).
// JPEG pixels may differ slightly from libjpeg's (OpenCV's) decoder; PNG is exact.
Image load_image(const std::string& path);

// The same from an encoded buffer in memory (e.g. an MJPEG camera frame); `what` names the
// source in error messages.
Image decode_image(const uint8_t* data, size_t size, const std::string& what);

// Pixel layouts accepted from callers' buffers.
enum class PixelFormat { RGB8, BGR8, RGBA8, BGRA8, GRAY8 };

int bytes_per_pixel(PixelFormat fmt);

// Copies a caller's buffer (row stride in bytes) into an RGB Image. Throws
// std::invalid_argument for a null pointer, non-positive size or a stride shorter than a row.
Image image_from_pixels(const uint8_t* pixels, int width, int height, size_t stride_bytes,
                        PixelFormat fmt);

}  // namespace exot
