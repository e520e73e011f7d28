// Running the sequences of `exot eval`: in this process, or spread over child processes of
// this same binary (--jobs N). Either way every sequence's result files are written to its
// job's folder (tracker/eval/eval_files.h), and the summary is read back from them, so it is
// the same whatever the number of processes.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "tracker/core/tracking_loop.h"
#include "tracker/eval/sequence_jobs.h"

namespace exot {

// Tracks every sequence of `jobs` with one tracker; `weights_fp` (weights_fingerprint() of the
// weights file) goes into each result's fingerprint. `progress_file` (if not empty) receives
// the frame and finished-sequence counts for a parent process; `show_progress` prints the
// progress line on stderr.
void run_jobs_in_process(const std::shared_ptr<const ExotWeights>& weights, const std::string& weights_fp,
                         const TrackerOptions& opt,
                         const std::vector<SequenceJob>& jobs, const std::string& progress_file, bool show_progress);

// Tracks them in `workers` child processes per split (its sequences split by length, longest
// first onto the least loaded), each running this binary with `child_args` followed by
// --root SPLIT_ROOT --out SPLIT_OUT --sequences LIST --threads threads/workers
// --progress-file F --child, and waits for them. Progress files live in out/.progress while
// the children run. The first child that fails stops the others; std::runtime_error says
// which one and how it ended.
void run_jobs_in_children(const std::vector<std::string>& child_args, const std::vector<SequenceJob>& jobs,
                          size_t workers, int threads, const std::string& out);

}  // namespace exot
