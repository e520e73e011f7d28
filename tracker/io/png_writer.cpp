#include "tracker/io/png_writer.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "tracker/io/atomic_file.h"

// The one place the library compiles stb_image_write. STATIC keeps its symbols private to
// this file, so a test program that compiles its own copy still links.
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_WRITE_STATIC
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif
#include <stb_image_write.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace exot {

namespace {

void append_to_buffer(void* context, void* data, int size) {
    if (size > 0) static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<size_t>(size));
}

}  // namespace

void write_png(const std::string& path, const Image& im) {
    if (im.empty() || im.rgb.size() < size_t(im.width) * im.height * 3)
        throw std::invalid_argument(path + ": cannot write an empty image");
    // Encoded in memory, then written complete-or-absent: an interrupted run leaves no cut picture.
    AtomicFile f(path);
    std::string png;
    const int ok = stbi_write_png_to_func(append_to_buffer, &png, im.width, im.height, 3, im.rgb.data(), im.width * 3);
    if (!ok) throw std::runtime_error(path + ": encoding the PNG failed");
    f.write(png);
    f.commit();
}

}  // namespace exot
