// Trackers side by side: the frames per second of one Tracker on one thread, against N Trackers
// (one thread each, sharing one Model) tracking the same frames in N threads at once. Their
// ratio is what following N targets at once gains over taking turns (at most N, on N free
// cores). Measured through the public API, as an embedding program would run it.
#pragma once

#include <string>
#include <vector>

#include "tracker/core/box.h"
#include "tracker/core/image.h"
#include "tracker/model/precision.h"

namespace exot {

struct ParallelTrackersFigures {
    int trackers = 0;         // Trackers run side by side; 0 = not measured
    int frames = 0;           // timed frames per Tracker (after a short warm-up)
    double one_fps = 0;       // one Tracker alone, 1 thread
    double parallel_fps = 0;  // all `trackers` together, frames of all of them per second
    double ratio() const { return one_fps > 0 ? parallel_fps / one_fps : 0; }
};

// Loads the weights once (shared by every Tracker), initialises each Tracker on frames[0] at
// `init` and tracks `count` frames cycling over the rest. Needs trackers >= 2, count >= 1.
ParallelTrackersFigures measure_parallel_trackers(const std::string& weights_path, Precision precision,
                                                  const std::vector<Image>& frames, const Box& init, int trackers,
                                                  int count);

// One line with both figures and the ratio; and the JSON value (an object, or null when not measured).
std::string describe(const ParallelTrackersFigures& f);
std::string to_json(const ParallelTrackersFigures& f);

}  // namespace exot
