#include "tracker/io/image_codec.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <stdexcept>
#include <system_error>

#include "tracker/io/jpeg_check.h"

// The one place stb_image is compiled. Only the formats a frame source can deliver.
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#define STBI_ONLY_JPEG
#define STBI_ONLY_BMP
#define STBI_FAILURE_USERMSG
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wunused-but-set-variable"
#endif
#include <stb_image.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace exot {

namespace {

struct StbFree {
    void operator()(stbi_uc* p) const { stbi_image_free(p); }
};

// A frame larger than this is refused before decoding: a few bytes of header can claim
// gigapixels (a decompression bomb); 8192 x 8192 is far beyond any tracking input.
constexpr long long kMaxPixels = 1LL << 26;

// The header's size when stb can read it; decode errors are left to the decoder's message.
void check_dimensions(bool have_info, int w, int h, const std::string& what) {
    if (have_info && w > 0 && h > 0 && static_cast<long long>(w) * h > kMaxPixels)
        throw std::runtime_error(what + ": image is " + std::to_string(w) + "x" + std::to_string(h) +
                                 ", more than the " + std::to_string(kMaxPixels) + " pixels a frame may have");
}

Image image_from_stb(stbi_uc* pixels, int w, int h, const std::string& what) {
    std::unique_ptr<stbi_uc, StbFree> owner(pixels);
    if (!pixels) {
        const char* reason = stbi_failure_reason();
        throw std::runtime_error(what + ": cannot decode image (" + (reason ? reason : "unknown error") + ")");
    }
    if (w <= 0 || h <= 0) throw std::runtime_error(what + ": image has zero size");
    Image im;
    im.width = w;
    im.height = h;
    im.rgb.assign(pixels, pixels + static_cast<size_t>(w) * static_cast<size_t>(h) * 3);
    return im;
}

}  // namespace

Image load_image(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status st = fs::status(path, ec);
    if (ec || !fs::exists(st)) throw std::runtime_error(path + ": file not found");
    if (!fs::is_regular_file(st)) throw std::runtime_error(path + ": not a regular file");
    const auto size = fs::file_size(path, ec);
    if (ec) throw std::runtime_error(path + ": cannot read file size (" + ec.message() + ")");
    if (size == 0) throw std::runtime_error(path + ": file is empty");

    // Read whole, then decoded like any buffer (one path, one set of checks).
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) throw std::runtime_error(path + ": cannot open file (" + std::strerror(errno) + ")");
    std::vector<uint8_t> bytes(static_cast<size_t>(size));
    const size_t got = std::fread(bytes.data(), 1, bytes.size(), f);
    const bool read_error = std::ferror(f) != 0;
    std::fclose(f);
    if (read_error || got != bytes.size()) throw std::runtime_error(path + ": cannot read file");
    return decode_image(bytes.data(), bytes.size(), path);
}

Image decode_image(const uint8_t* data, size_t size, const std::string& what) {
    if (!data || size == 0) throw std::runtime_error(what + ": empty buffer");
    if (size > static_cast<size_t>(std::numeric_limits<int>::max()))
        throw std::runtime_error(what + ": encoded image too large");
    if (jpeg_huffman_table_overflows(data, size))
        throw std::runtime_error(what + ": cannot decode image (corrupt JPEG: a Huffman table with more than 256 codes)");
    int w = 0, h = 0, n = 0;
    const bool have_info = stbi_info_from_memory(data, static_cast<int>(size), &w, &h, &n) != 0;
    check_dimensions(have_info, w, h, what);
    stbi_uc* pixels = stbi_load_from_memory(data, static_cast<int>(size), &w, &h, &n, 3);
    return image_from_stb(pixels, w, h, what);
}

}  // namespace exot
