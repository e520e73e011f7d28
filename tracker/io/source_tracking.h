// The frame loop of `exot track`: the first frame of a source initialises the tracker at the
// given box, every later frame is tracked -- or replayed from a reference
// (tracker/io/reference_replay.h) -- and handed to a callback as soon as it is done.
#pragma once

#include <csignal>
#include <functional>
#include <string>
#include <vector>

#include "tracker/core/tracking_loop.h"
#include "tracker/io/frame_source.h"
#include "tracker/io/frame_time_median.h"
#include "tracker/io/reference_replay.h"

namespace exot {

struct SourceTrackingOptions {
    long max_frames = -1;                              // frames in all, initialisation included; < 0: no limit
    const volatile std::sig_atomic_t* stop = nullptr;  // non-zero ends the loop (Ctrl-C on a camera)
    ReferenceReplay* replay = nullptr;                 // replays up to the reference's last row
    std::string dump_dir;                              // "": none; else frame 1's tensors (tensor_dump.h)
};

// Called for every frame, the initialisation frame first; `frame` and `name` as the source gave them.
using TrackedFrameCallback = std::function<void(const FrameResult& r, const Image& frame, const std::string& name)>;

// Runs the loop until the source ends or an option stops it; returns the median time of the
// frames after the initialisation (in fixed memory, however long the run). Throws std::runtime_error for a source without frames; a
// read error of the source is rethrown unless `stop` was set while it waited.
FrameTimeMedian track_source(TrackingLoop& tracker, FrameSource& source, const Box& init,
                                 const SourceTrackingOptions& options, const TrackedFrameCallback& on_frame);

}  // namespace exot
