// Boxes in frame pixels and the upstream tracker's box arithmetic (Python semantics).
#pragma once

#include <cstdint>

namespace exot {

// Top-left corner and size, in pixels of the full frame.
struct Box {
    double x = 0, y = 0, w = 0, h = 0;
};

// True when the box says the target is in view: all coordinates finite and w > 0, h > 0
// (the benchmarks write -1,-1,-1,-1 or NaN for an absent target).
bool box_present(const Box& b);

// Python's round(): nearest integer, ties to even (round(2.5) == 2, round(-0.5) == 0),
// independent of the floating-point rounding mode.
double python_round(double v);

// Maps the network's normalised (cx, cy, w, h) in the search crop back to a frame box, as
// upstream map_box_back: `pred * search_size / resize_factor` is float32 tensor math, the rest
// Python doubles around the (unrounded) centre of `state`, the box the crop was taken around.
Box map_box_back(const float pred_cxcywh[4], const Box& state, double resize_factor, int search_size);

// Upstream clip_box: keeps at least `margin` pixels of the box inside a frame of
// frame_h x frame_w and makes w, h >= margin. Python min/max semantics, so a NaN
// coordinate resolves to the bound instead of propagating.
Box clip_box(const Box& box, int frame_h, int frame_w, double margin = 10.0);

// The box's centre minus the frame's centre, in pixels (+x right, +y down): what a robot
// steers on to keep the target in the middle of the view.
void center_offset(const Box& box, int frame_w, int frame_h, double* dx, double* dy);

}  // namespace exot
