// The frame loop of `exot track`: the first frame of a source initialises the tracker at the
// given box, every later frame is tracked -- or replayed from a reference
// (tracker/io/reference_replay.h) -- and handed to a callback as soon as it is done. Frames the
// source cannot read are skipped and reported when asked to; line commands from a control
// channel re-initialise the tracker or end the run.
#pragma once

#include <csignal>
#include <functional>
#include <string>
#include <vector>

#include "tracker/core/tracking_loop.h"
#include "tracker/io/control_channel.h"
#include "tracker/io/frame_source.h"
#include "tracker/io/frame_time_median.h"
#include "tracker/io/reference_replay.h"
#include "tracker/io/results_json.h"

namespace exot {

struct SourceTrackingOptions {
    long max_frames = -1;                              // frames in all, initialisation included; < 0: no limit
    const volatile std::sig_atomic_t* stop = nullptr;  // non-zero ends the loop (SIGINT, SIGTERM)
    ReferenceReplay* replay = nullptr;                 // replays up to the reference's last row
    std::string dump_dir;                              // "": none; else frame 1's tensors (tensor_dump.h)
    // A frame the source cannot read (FrameReadError) or of another size than the first: reported
    // through on_error and skipped. false: it ends the run (the exception propagates).
    bool skip_bad_frames = false;
    ControlChannel* control = nullptr;  // commands taken before each frame
};

struct SourceTrackingCallbacks {
    // Every frame, the initialisation frames first; `frame` and `name` as the source gave them.
    std::function<void(const FrameResult& r, const Image& frame, const std::string& name, const FrameRecordContext& ctx)>
        on_frame;
    // A frame skipped (skip_bad_frames): its label and why.
    std::function<void(const std::string& name, const std::string& message)> on_error;
    // A control command taken; `error` non-empty when it was refused (and ignored).
    std::function<void(const ControlCommand& c, const std::string& error)> on_control;
};

struct SourceRunSummary {
    FrameTimeMedian ms;      // network time of the tracked frames after initialisation (fixed memory)
    size_t frames = 0;       // frames handed to on_frame (initialisation frames included)
    long frame_errors = 0;   // frames skipped
    long dropped = 0;        // frames the source dropped (a camera's latest-frame mode)
    std::string end;         // why the loop ended: "end of source", "max-frames", "signal", "quit", "end of replay"
};

// Runs the loop until the source ends or an option stops it. Throws std::runtime_error for a
// source without a readable frame; a read error of the source is rethrown unless `stop` was
// set while it waited.
SourceRunSummary track_source(TrackingLoop& tracker, FrameSource& source, const Box& init,
                              const SourceTrackingOptions& options, const SourceTrackingCallbacks& callbacks);

}  // namespace exot
