// A tiny built-in 5x7 bitmap font (digits, capitals, a little punctuation) for writing scores
// on frames and labels on plots without a font library. Lower case prints as upper case;
// other characters print as '?'.
#pragma once

#include <string>

#include "tracker/core/image.h"
#include "tracker/viz/raster.h"

namespace exot {

constexpr int kGlyphWidth = 5, kGlyphHeight = 7;

// Each glyph cell is (kGlyphWidth + 1) x (kGlyphHeight + 1) pixels times `scale`.
int text_width(const std::string& text, int scale);
int text_height(int scale);

// Writes `text` with its top-left corner at (x, y), clipped to the image.
void draw_text(Image& im, int x, int y, const std::string& text, Rgb color, int scale);
// The same on a filled background box with a one-cell-pixel margin, for legibility on video.
void draw_label(Image& im, int x, int y, const std::string& text, Rgb color, Rgb background, int scale);

}  // namespace exot
