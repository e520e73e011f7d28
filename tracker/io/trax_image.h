// A TraX image argument (tracker/io/trax_message.h) -> the tracker's RGB Image.
#pragma once

#include "tracker/core/image.h"
#include "tracker/io/trax_message.h"

namespace exot {

// Path: the file read as `exot track` reads a frame (image_codec.h); Memory: rgb rows as they
// are, gray8 expanded to RGB, gray16 (host byte order, as libtrax sends it) reduced to its
// high byte; Data: the JPEG/PNG decoded. Throws std::runtime_error naming the problem for an
// unreadable file or buffer and for a URL (the server reads no remote resources).
Image image_from_trax_argument(const trax::ImageArgument& a);

}  // namespace exot
