// The exit plot of `exot track --visualize`: the perturbed score and its moving average over
// the frames with the exit threshold, a band marking the frames the tracker called "exit",
// and, when ground truth is known, a band marking where the target really was in view.
#pragma once

#include <cmath>
#include <vector>

#include "tracker/core/image.h"

namespace exot {

struct ExitPlotData {
    std::vector<int> frame;  // frame numbers, one per point
    std::vector<float> score_perturbed, score_avg;
    std::vector<bool> exit;
    std::vector<int> present;  // ground truth per point: 1 in view, 0 absent, -1 unknown; empty = none
    double threshold = NAN;    // the exit threshold (drawn when finite)
};

// Throws std::invalid_argument when the series lengths differ or the size is too small.
Image render_exit_plot(const ExitPlotData& d, int width = 800, int height = 360);

}  // namespace exot
