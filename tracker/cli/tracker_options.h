// Pieces shared by the exot subcommands: options every tracking command takes, and frame and
// box input with the error messages a user needs.
#pragma once

#include <string>

#include "tracker/core/box.h"
#include "tracker/cli/args.h"
#include "tracker/core/tracking_loop.h"

namespace exot {

// --config FILE (an options file, tracker/io/options_file.h), then --epsilon, --exit-window,
// --exit-threshold, --no-odin, which override the file's values.
TrackerOptions tracker_options(const CliArgs& a);

// --precision fp32|bf16|int8 (fp32 when absent; anything else a usage error), checked against
// this CPU and the active ISA (require_precision: an error naming what is missing).
Precision precision_option(const CliArgs& a);
int default_threads();
// "x,y,w,h" -> Box; UsageError for anything but 4 finite numbers with w, h > 0.
Box parse_box(const std::string& s, const std::string& what);
// DIR/init.txt (one "x,y,w,h" line), else a UsageError asking for --init.
Box read_init_file(const std::string& dir);

// `frames` when it is a benchmark sequence folder (TREK-150 layout: DIR/img/ and
// DIR/groundtruth_rect.txt), tracked from its frames in img/; "" otherwise.
std::string sequence_folder_of(const std::string& frames);
// The box to start from: --init, else the first ground-truth box of `sequence_dir`, else
// `frames_folder`/init.txt; a UsageError when there is none (a video or a camera).
Box initial_box(const CliArgs& a, const std::string& sequence_dir, const std::string& frames_folder);

}  // namespace exot
