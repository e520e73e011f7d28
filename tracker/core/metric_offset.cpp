#include "tracker/core/metric_offset.h"

#include <cmath>
#include <stdexcept>

namespace exot {

void check_metric_camera(const MetricCamera& c) {
    if (!(std::isfinite(c.fx) && c.fx > 0) || !(std::isfinite(c.fy) && c.fy > 0))
        throw std::invalid_argument("intrinsics: fx and fy must be positive numbers of pixels");
    if (!std::isfinite(c.cx) || !std::isfinite(c.cy)) throw std::invalid_argument("intrinsics: cx and cy must be finite");
    const bool depth = c.depth_m != 0, scale = c.px_per_mm != 0;
    if (depth == scale) throw std::invalid_argument("metric offset: give exactly one of a depth (metres) and a px-per-mm scale");
    if (depth && !(std::isfinite(c.depth_m) && c.depth_m > 0))
        throw std::invalid_argument("metric offset: the depth must be a positive number of metres");
    if (scale && !(std::isfinite(c.px_per_mm) && c.px_per_mm > 0))
        throw std::invalid_argument("metric offset: px-per-mm must be positive");
}

void metric_offset(const Box& box, const MetricCamera& c, double* x_m, double* y_m) {
    const double du = box.x + 0.5 * box.w - c.cx, dv = box.y + 0.5 * box.h - c.cy;
    if (c.depth_m > 0) {
        *x_m = du * c.depth_m / c.fx;
        *y_m = dv * c.depth_m / c.fy;
    } else {
        *x_m = du / (1000.0 * c.px_per_mm);
        *y_m = dv / (1000.0 * c.px_per_mm);
    }
}

}  // namespace exot
