// The median frame time of a run of any length in fixed memory: a histogram of 1% wide
// logarithmic bins from 1 microsecond to 1000 seconds (about 2100 counters, 17 KB), so a camera
// running for days costs no more than a 30-frame clip. The median is the geometric centre of
// the bin holding the middle sample: within 0.5% of the exact median (times outside the range
// count in the first or last bin).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace exot {

class FrameTimeMedian {
public:
    FrameTimeMedian();
    void add(double ms);
    size_t count() const { return count_; }
    // 0 when nothing was added; else the bin of the sample sorted[n / 2].
    double median_ms() const;
    // Relative half-width of a bin: the median's worst-case error.
    static double relative_precision();

private:
    std::vector<uint64_t> bins_;
    size_t count_ = 0;
};

}  // namespace exot
