// The box centre's offset from the camera's optical axis in metres, for a robot that moves its
// gripper by it. Pinhole model with the pixel's depth known: either a fixed distance Z to the
// belt plane (X = (u - cx) Z / fx, Y = (v - cy) Z / fy) or a known scale of that plane in
// pixels per millimetre (X = (u - cx) / (1000 s), Y = (v - cy) / (1000 s)), in the camera frame
// (x right, y down, as the image axes). (u, v) is the box centre in pixels.
#pragma once

#include <string>

#include "tracker/core/box.h"

namespace exot {

struct MetricCamera {
    double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
    double depth_m = 0;    // > 0: the belt's distance along the optical axis, metres
    double px_per_mm = 0;  // > 0 instead of depth: the belt plane's scale
    bool enabled() const { return fx > 0 && fy > 0 && (depth_m > 0 || px_per_mm > 0); }
};

// Throws std::invalid_argument naming what is wrong: fx or fy <= 0 or not finite, cx or cy not
// finite, neither or both of depth and px_per_mm set, or one of them <= 0.
void check_metric_camera(const MetricCamera& c);

// The offset of the box centre in metres (x right, y down); `c` must pass check_metric_camera.
void metric_offset(const Box& box, const MetricCamera& c, double* x_m, double* y_m);

}  // namespace exot
