#include "tracker/io/png_writer.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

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

struct Sink {
    std::FILE* f;
    bool failed;
};

void append_to_file(void* context, void* data, int size) {
    auto* sink = static_cast<Sink*>(context);
    if (size > 0 && std::fwrite(data, 1, static_cast<size_t>(size), sink->f) != static_cast<size_t>(size))
        sink->failed = true;
}

}  // namespace

void write_png(const std::string& path, const Image& im) {
    if (im.empty() || im.rgb.size() < size_t(im.width) * im.height * 3)
        throw std::invalid_argument(path + ": cannot write an empty image");
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) throw std::runtime_error(path + ": cannot create: " + std::strerror(errno));
    Sink sink{f, false};
    const int ok = stbi_write_png_to_func(append_to_file, &sink, im.width, im.height, 3, im.rgb.data(), im.width * 3);
    const bool close_error = std::fclose(f) != 0;
    if (!ok || sink.failed || close_error) throw std::runtime_error(path + ": writing the PNG failed");
}

}  // namespace exot
