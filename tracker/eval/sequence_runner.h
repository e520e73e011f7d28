// Tracking one annotated sequence as the benchmarks do: frames before the first visible box
// are not tracked, the tracker starts from that box, and every later frame is tracked.
#pragma once

#include <cstddef>
#include <functional>

#include "tracker/eval/dataset.h"
#include "tracker/eval/eval_files.h"
#include "tracker/core/tracking_loop.h"

namespace exot {

// `on_frame(i)` is called after frame i. Errors (an unreadable frame, a bad box) are thrown
// as std::runtime_error naming the sequence.
SequenceRun run_sequence(TrackingLoop& tracker, const Sequence& seq,
                         const std::function<void(size_t)>& on_frame = nullptr);

}  // namespace exot
