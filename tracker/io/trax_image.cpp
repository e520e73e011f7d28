#include "tracker/io/trax_image.h"

#include <cstring>
#include <stdexcept>

#include "tracker/io/image_codec.h"

namespace exot {

Image image_from_trax_argument(const trax::ImageArgument& a) {
    using Kind = trax::ImageArgument::Kind;
    switch (a.kind) {
        case Kind::Path: return load_image(a.path);
        case Kind::Data: return decode_image(a.bytes.data(), a.bytes.size(), "TraX data image (" + a.format + ")");
        case Kind::Url: throw std::runtime_error("image '" + a.path + "' is a URL; this server reads files, memory and data images");
        case Kind::Memory: break;
    }
    if (a.format == "rgb") return image_from_pixels(a.bytes.data(), a.width, a.height, size_t(a.width) * 3, PixelFormat::RGB8);
    if (a.format == "gray8") return image_from_pixels(a.bytes.data(), a.width, a.height, size_t(a.width), PixelFormat::GRAY8);
    std::vector<uint8_t> high(size_t(a.width) * a.height);
    for (size_t i = 0; i < high.size(); ++i) {
        uint16_t v;
        std::memcpy(&v, a.bytes.data() + 2 * i, 2);
        high[i] = static_cast<uint8_t>(v >> 8);
    }
    return image_from_pixels(high.data(), a.width, a.height, size_t(a.width), PixelFormat::GRAY8);
}

}  // namespace exot
