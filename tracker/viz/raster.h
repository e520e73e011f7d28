// Drawing on RGB Images for the visual outputs (annotated frames, the exit plot): filled
// rectangles, box outlines and thick lines, all clipped to the image.
#pragma once

#include <cstdint>

#include "tracker/core/box.h"
#include "tracker/core/image.h"

namespace exot {

struct Rgb {
    uint8_t r = 0, g = 0, b = 0;
};

// Pixels x0 <= x < x1, y0 <= y < y1.
void fill_rect(Image& im, int x0, int y0, int x1, int y1, Rgb c);
// Outline `thickness` pixels wide, drawn inside the box's pixel extent.
void draw_box(Image& im, const Box& b, Rgb c, int thickness);
// The same outline in dashes of `dash` pixels with equal gaps (a box that is not a measurement).
void draw_dashed_box(Image& im, const Box& b, Rgb c, int thickness, int dash);
// A line of about `thickness` pixels between two points (pixel centres).
void draw_line(Image& im, double x0, double y0, double x1, double y1, Rgb c, int thickness);
// Blends `c` over the pixels of the rectangle with weight alpha in [0, 1].
void shade_rect(Image& im, int x0, int y0, int x1, int y1, Rgb c, double alpha);

}  // namespace exot
