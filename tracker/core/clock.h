// The two clocks of the outputs: monotonic seconds (CLOCK_MONOTONIC, the clock V4L2 stamps
// camera buffers with; comparable between processes on one machine, not across boots) and
// wall-clock Unix time (seconds since 1970 UTC, for logs; it may jump).
#pragma once

#include <chrono>

namespace exot {

inline double monotonic_seconds() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

inline double wall_seconds() {
    return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace exot
