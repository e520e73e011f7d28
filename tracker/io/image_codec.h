// Image files and encoded buffers -> Image (stb_image; the one place it is compiled).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "tracker/core/image.h"

namespace exot {

// Decodes a PNG, JPEG or BMP file. Grayscale is expanded to RGB and alpha is dropped;
// 16-bit PNG samples are reduced to their high byte (as OpenCV's IMREAD_COLOR does).
// Throws std::runtime_error("<path>: <reason>") when the file is missing, empty, undecodable,
// or claims more than 2^26 pixels (8192 x 8192; checked from the header, before the rest of the
// file is read or decoded), or is larger than 256 MiB (more than such an image needs).
// JPEG pixels may differ slightly from libjpeg's (OpenCV's) decoder; PNG is exact.
Image load_image(const std::string& path);

// The same from an encoded buffer in memory (e.g. an MJPEG camera frame); `what` names the
// source in error messages.
Image decode_image(const uint8_t* data, size_t size, const std::string& what);

}  // namespace exot
