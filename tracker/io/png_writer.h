// Writing an RGB Image as a PNG file (annotated frames, plots).
#pragma once

#include <string>

#include "tracker/core/image.h"

namespace exot {

// Throws std::invalid_argument for an empty image, std::runtime_error naming the path when
// the file cannot be written.
void write_png(const std::string& path, const Image& im);

}  // namespace exot
