#include "tracker/core/image.h"

#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace exot {

int bytes_per_pixel(PixelFormat fmt) {
    switch (fmt) {
        case PixelFormat::RGB8:
        case PixelFormat::BGR8: return 3;
        case PixelFormat::RGBA8:
        case PixelFormat::BGRA8: return 4;
        case PixelFormat::GRAY8: return 1;
    }
    throw std::invalid_argument("image_from_pixels: unknown pixel format");
}

bool frame_size_ok(long long width, long long height) {
    return width > 0 && height > 0 && width <= kMaxFramePixels && height <= kMaxFramePixels / width;
}

Image image_from_pixels(const uint8_t* pixels, int width, int height, size_t stride_bytes,
                        PixelFormat fmt) {
    if (!pixels) throw std::invalid_argument("image_from_pixels: null pixel pointer");
    if (width <= 0 || height <= 0)
        throw std::invalid_argument("image_from_pixels: width and height must be positive (got " +
                                    std::to_string(width) + "x" + std::to_string(height) + ")");
    if (!frame_size_ok(width, height))
        throw std::invalid_argument("image_from_pixels: " + std::to_string(width) + "x" + std::to_string(height) +
                                    " is more than the " + std::to_string(kMaxFramePixels) +
                                    " pixels a frame may have");
    const int bpp = bytes_per_pixel(fmt);
    const size_t row_bytes = static_cast<size_t>(width) * static_cast<size_t>(bpp);
    if (stride_bytes < row_bytes)
        throw std::invalid_argument("image_from_pixels: stride " + std::to_string(stride_bytes) +
                                    " is shorter than a row of " + std::to_string(row_bytes) + " bytes");
    if (stride_bytes > std::numeric_limits<size_t>::max() / static_cast<size_t>(height))
        throw std::invalid_argument("image_from_pixels: stride " + std::to_string(stride_bytes) + " is impossibly long");
    Image im;
    im.width = width;
    im.height = height;
    im.rgb.resize(static_cast<size_t>(width) * static_cast<size_t>(height) * 3);
    // Channel positions of R, G, B inside one source pixel.
    int r = 0, g = 1, b = 2;
    if (fmt == PixelFormat::BGR8 || fmt == PixelFormat::BGRA8) { r = 2; b = 0; }
    if (fmt == PixelFormat::GRAY8) { r = g = b = 0; }
    for (int y = 0; y < height; ++y) {
        const uint8_t* s = pixels + static_cast<size_t>(y) * stride_bytes;
        uint8_t* d = im.rgb.data() + static_cast<size_t>(y) * 3 * width;
        if (fmt == PixelFormat::RGB8) {
            std::memcpy(d, s, row_bytes);
            continue;
        }
        for (int x = 0; x < width; ++x, s += bpp, d += 3) {
            d[0] = s[r];
            d[1] = s[g];
            d[2] = s[b];
        }
    }
    return im;
}

}  // namespace exot
