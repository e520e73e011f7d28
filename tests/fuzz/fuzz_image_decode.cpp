// libFuzzer target: bytes -> decode_image (stb_image: PNG, JPEG, BMP). Any input must end in a
// std::runtime_error or a well-formed RGB image -- never a crash or a sanitizer report.
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "tracker/io/image_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    try {
        const exot::Image im = exot::decode_image(data, size, "fuzz");
        if (im.empty() || im.rgb.size() != size_t(im.width) * size_t(im.height) * 3) __builtin_trap();
    } catch (const std::runtime_error&) {
        // Rejected with a message: fine.
    }
    return 0;
}
