// A FrameView over an engine Image (RGB8, rows without padding), for in-tree code that holds
// its frames as tracker/core Images and drives the public API (the bench, the tests). Not part
// of the installed header.
#pragma once

#include <exot/exot.h>

#include "tracker/core/image.h"

namespace exot::api {

inline FrameView view_of(const exot::Image& im) {
    FrameView v;
    v.data = im.rgb.data();
    v.width = im.width;
    v.height = im.height;
    v.format = PixelFormat::RGB8;
    return v;
}

}  // namespace exot::api
