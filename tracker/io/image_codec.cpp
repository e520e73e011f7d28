#include "tracker/io/image_codec.h"

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdint>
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

// A frame larger than kMaxFramePixels (tracker/core/image.h) is refused before decoding: a few
// bytes of header can claim gigapixels (a decompression bomb).
constexpr long long kMaxPixels = kMaxFramePixels;

// No encoded frame within the pixel limit is larger: an 8192 x 8192 RGB BMP or stored
// (uncompressed) PNG is about 193 MiB.
constexpr std::uintmax_t kMaxEncodedBytes = std::uintmax_t(256) << 20;
// Enough for any PNG or BMP header and a JPEG's SOF after typical metadata segments.
constexpr std::uintmax_t kHeaderProbeBytes = 256 << 10;

// The header's size when stb can read it; decode errors are left to the decoder's message.
void check_dimensions(bool have_info, int w, int h, const std::string& what) {
    if (have_info && w > 0 && h > 0 && static_cast<long long>(w) * h > kMaxPixels)
        throw std::runtime_error(what + ": image is " + std::to_string(w) + "x" + std::to_string(h) +
                                 ", more than the " + std::to_string(kMaxPixels) + " pixels a frame may have");
}

// PNG and BMP keep their size at fixed places; read here because stb_image's info refuses
// sizes it would not decode without saying what they are. JPEG is left to stb.
bool header_dimensions(const uint8_t* b, size_t n, int* w, int* h) {
    auto be32 = [&](size_t o) { return uint32_t(b[o]) << 24 | uint32_t(b[o + 1]) << 16 | uint32_t(b[o + 2]) << 8 | b[o + 3]; };
    auto le32 = [&](size_t o) { return uint32_t(b[o]) | uint32_t(b[o + 1]) << 8 | uint32_t(b[o + 2]) << 16 | uint32_t(b[o + 3]) << 24; };
    if (n >= 24 && std::memcmp(b, "\x89PNG\r\n\x1a\n", 8) == 0 && std::memcmp(b + 12, "IHDR", 4) == 0) {
        const uint32_t pw = be32(16), ph = be32(20);
        if (pw == 0 || ph == 0 || pw > 0x7fffffff || ph > 0x7fffffff) return false;
        *w = static_cast<int>(pw);
        *h = static_cast<int>(ph);
        return true;
    }
    if (n >= 26 && b[0] == 'B' && b[1] == 'M' && le32(14) >= 40) {  // BITMAPINFOHEADER or later
        const int32_t bw = static_cast<int32_t>(le32(18)), bh = static_cast<int32_t>(le32(22));
        if (bw <= 0 || bh == 0 || bh == INT32_MIN) return false;
        *w = bw;
        *h = bh < 0 ? -bh : bh;  // negative: rows stored top-down
        return true;
    }
    return false;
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

    if (size > kMaxEncodedBytes)
        throw std::runtime_error(path + ": file is " + std::to_string(size) + " bytes, more than the " +
                                 std::to_string(kMaxEncodedBytes >> 20) + " MiB an image within the pixel limit needs");

    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) throw std::runtime_error(path + ": cannot open file (" + std::strerror(errno) + ")");
    std::unique_ptr<FILE, int (*)(FILE*)> closer(f, std::fclose);
    // The header first: a file claiming too many pixels is refused before the rest is read.
    std::vector<uint8_t> bytes(static_cast<size_t>(std::min<std::uintmax_t>(size, kHeaderProbeBytes)));
    size_t got = std::fread(bytes.data(), 1, bytes.size(), f);
    if (got == bytes.size() && got < size) {
        int w = 0, h = 0, n = 0;
        if (header_dimensions(bytes.data(), got, &w, &h) ||
            stbi_info_from_memory(bytes.data(), static_cast<int>(got), &w, &h, &n))
            check_dimensions(true, w, h, path);
        bytes.resize(static_cast<size_t>(size));
        got += std::fread(bytes.data() + got, 1, bytes.size() - got, f);
    }
    if (std::ferror(f) != 0 || got != bytes.size()) throw std::runtime_error(path + ": cannot read file");
    // Then decoded like any buffer (one path, one set of checks).
    return decode_image(bytes.data(), bytes.size(), path);
}

Image decode_image(const uint8_t* data, size_t size, const std::string& what) {
    if (!data || size == 0) throw std::runtime_error(what + ": empty buffer");
    if (size > static_cast<size_t>(std::numeric_limits<int>::max()))
        throw std::runtime_error(what + ": encoded image too large");
    if (jpeg_huffman_table_overflows(data, size))
        throw std::runtime_error(what + ": cannot decode image (corrupt JPEG: a Huffman table with more than 256 codes)");
    int w = 0, h = 0, n = 0;
    const bool have_info =
        header_dimensions(data, size, &w, &h) || stbi_info_from_memory(data, static_cast<int>(size), &w, &h, &n) != 0;
    check_dimensions(have_info, w, h, what);
    stbi_uc* pixels = stbi_load_from_memory(data, static_cast<int>(size), &w, &h, &n, 3);
    return image_from_stb(pixels, w, h, what);
}

}  // namespace exot
