// A plain x-y line chart rendered into an RGB Image (success plots of `exot eval`): axes
// with ticks and numbers, a title, axis labels and a legend, drawn with tracker/viz/raster.h and
// the built-in font.
#pragma once

#include <string>
#include <vector>

#include "tracker/core/image.h"
#include "tracker/viz/raster.h"

namespace exot {

struct PlotSeries {
    std::vector<double> x, y;  // same length; a non-finite point breaks the line
    Rgb color{20, 70, 200};
    std::string label;  // legend text; "" = not in the legend
};

struct LinePlot {
    std::string title, x_label, y_label;
    double x_min = 0, x_max = 1, y_min = 0, y_max = 1;  // the axes' range
    std::vector<PlotSeries> series;
};

// Throws std::invalid_argument for an empty or inverted range, series of unequal x / y
// lengths, or a size below 200 x 150.
Image render_line_plot(const LinePlot& plot, int width = 640, int height = 480);

}  // namespace exot
