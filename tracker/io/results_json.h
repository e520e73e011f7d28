// `exot track --jsonl`: one JSON object per frame, for programs reading the tracker's stdout.
#pragma once

#include <string>

#include "tracker/core/tracking_loop.h"

namespace exot {

// {"frame":N,"name":"...","box":{"x":..,"y":..,"w":..,"h":..},"conf":..,"score":..,
//  "score_perturbed":..,"score_avg":..,"exit":false,"non_finite":false,"ms":..,
//  "center_offset_x":..,"center_offset_y":..} on one line without a newline. The centre
// offset is the box centre minus the frame centre in pixels; non-finite numbers are null.
std::string format_json_line(const FrameResult& r, int frame_width, int frame_height, const std::string& name);

}  // namespace exot
