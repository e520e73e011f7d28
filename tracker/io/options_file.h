// The sidecar tracker-options file that `exot calibrate` writes and `exot track --config`
// reads: plain "key = value" lines, '#' starts a comment, blank lines are ignored.
//
//     odin_epsilon = 0.005      # ODIN step (>= 0)
//     exit_threshold = 0.61     # phi: exit when the moving average of S(x_hat) < phi
//     exit_window = 20          # frames in the moving average (>= 1)
//     exit_hold = 1             # hold the search state on low-score frames (0 or 1)
//     hold_threshold = -1.4     # the hold's threshold on the frame's score (default: exit_threshold)
//     exit_frames_on = 1        # hysteresis: frames below phi before the exit flag goes up (>= 1)
//     exit_frames_off = 1       #             frames at or above phi before it goes down (>= 1)
//
// Every key is optional; a key the file does not set keeps the caller's value.
#pragma once

#include <string>

#include "tracker/core/tracking_loop.h"

namespace exot {

// Applies the keys found in `path` to `opt`. Throws std::runtime_error naming the file and
// line for a missing file, an unknown or repeated key, a line without '=', or a bad value.
void read_options_file(const std::string& path, TrackerOptions& opt);

// Writes odin_epsilon, exit_threshold and exit_window of `opt` (each must be set: epsilon
// >= 0, window >= 1, finite threshold), exit_hold when set (>= 0) and the hysteresis when not 1,
// after `comment` (each of its lines prefixed "# ").
// Numbers are written with the fewest digits that read back to the same double.
void write_options_file(const std::string& path, const TrackerOptions& opt, const std::string& comment = "");

}  // namespace exot
