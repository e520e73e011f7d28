// `exot track --jsonl`: one JSON object per line, for programs reading the tracker's stdout.
// A line with an "event" key is an event (exit, return, init, frame_error, control_error, end,
// error); every other line is a frame.
#pragma once

#include <cmath>
#include <string>

#include "tracker/core/box.h"
#include "tracker/core/metric_offset.h"
#include "tracker/core/tracking_loop.h"

namespace exot {

// What the loop around the tracker knows of a frame: its times and the optional camera model.
struct FrameRecordContext {
    double t_capture = NAN;    // monotonic seconds (CLOCK_MONOTONIC) the frame was captured
    double t_done = NAN;       // monotonic seconds its result was ready
    double t_done_wall = NAN;  // the same as Unix time (seconds since 1970, UTC)
    double ms_read = NAN;      // reading and decoding the frame
    double ms_total = NAN;     // read + track (+ the tracker's own copy)
    const MetricCamera* camera = nullptr;  // enabled: the offset in metres too
};

// {"frame":N,"name":"...","state":"tracking|held|exited","frames_since_measured":K,
//  "box":{"x":..,"y":..,"w":..,"h":..},"conf":..,"score":..,"score_perturbed":..,"score_avg":..,
//  "exit":false,"non_finite":false,"width":W,"height":H,"t_capture":..,"t_done":..,
//  "t_done_wall":..,"ms":..,"ms_read":..,"ms_network":..,"center_offset_x":..,
//  "center_offset_y":..,"offset_m":{"x":..,"y":..}} on one line without a newline.
// The centre offsets are the box centre minus the frame centre in pixels, and null unless the
// state is "tracking" (the box is a measurement); offset_m is present only with a camera model
// (null likewise). The initialisation frame's scores are null (nothing was scored). Numbers
// are the shortest decimals that read back exactly; non-finite ones are null.
std::string format_json_line(const FrameResult& r, const std::string& name, const FrameRecordContext& ctx);

// {"event":"exit"|"return","frame":N,"name":"...","t_capture":..} for a frame whose exit flag
// went up or down; "" when it did neither.
std::string format_edge_event(const FrameResult& r, const std::string& name, const FrameRecordContext& ctx);

// {"event":KIND,"message":"..."} plus the extra members given as "key":value JSON text.
std::string format_event(const std::string& kind, const std::string& message, const std::string& extra_members = "");

}  // namespace exot
