// clip_a of the shared fixtures (the sequence the parity tests replay): its frames, its
// initial box, the reference's per-frame table, and how far two boxes lie apart.
#pragma once

#include <string>

#include "tracker/core/box.h"
#include "tracker/io/reference_table.h"

namespace exot_test {

// <fixtures>/clip_a/frame_NNNN.png
std::string clip_a_frame_path(int i);
// <fixtures>/clip_a/init.txt ("x,y,w,h").
exot::Box clip_a_init_box();
// <fixtures>/clip_a/reference/frames.tsv: the reference tracker's values, a row per frame.
exot::ReferenceTable clip_a_reference_frames();

// The largest of the four coordinate differences, in pixels.
double box_distance(const exot::Box& a, const exot::Box& b);

}  // namespace exot_test
