// clip_a of the shared fixtures (the sequence the parity tests replay): its frames, its
// initial box, and how far two boxes lie apart.
#pragma once

#include <string>

#include "tracker/core/box.h"

namespace exot_test {

// <fixtures>/clip_a/frame_NNNN.png
std::string clip_a_frame_path(int i);
// <fixtures>/clip_a/init.txt ("x,y,w,h").
exot::Box clip_a_init_box();

// The largest of the four coordinate differences, in pixels.
double box_distance(const exot::Box& a, const exot::Box& b);

}  // namespace exot_test
