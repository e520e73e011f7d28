#include "tracker/io/frame_time_median.h"

#include <cmath>

namespace exot {
namespace {

constexpr double kLowestMs = 1e-3;   // 1 microsecond
constexpr double kHighestMs = 1e6;   // 1000 seconds
constexpr double kGrowth = 1.01;     // each bin 1% wider than the previous one

size_t bin_count() { return static_cast<size_t>(std::ceil(std::log(kHighestMs / kLowestMs) / std::log(kGrowth))); }

}  // namespace

FrameTimeMedian::FrameTimeMedian() : bins_(bin_count(), 0) {}

double FrameTimeMedian::relative_precision() { return std::sqrt(kGrowth) - 1; }

void FrameTimeMedian::add(double ms) {
    size_t bin = 0;
    if (ms > kLowestMs) {  // NaN and tiny values land in the first bin
        const double b = std::floor(std::log(ms / kLowestMs) / std::log(kGrowth));
        bin = b >= static_cast<double>(bins_.size() - 1) ? bins_.size() - 1 : static_cast<size_t>(b);
    }
    ++bins_[bin];
    ++count_;
}

double FrameTimeMedian::median_ms() const {
    if (count_ == 0) return 0;
    const size_t rank = count_ / 2;  // 0-based index of the sample sorted[n / 2]
    size_t seen = 0;
    for (size_t b = 0; b < bins_.size(); ++b) {
        seen += bins_[b];
        if (seen > rank) return kLowestMs * std::pow(kGrowth, static_cast<double>(b) + 0.5);
    }
    return kHighestMs;
}

}  // namespace exot
