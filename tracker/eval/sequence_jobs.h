// What `exot eval` tracks: per split of the benchmark, the selected sequences and the folder
// their result files go to; the selection by name and, for --resume, the sequences whose
// results are already complete.
#pragma once

#include <string>
#include <vector>

#include "tracker/eval/benchmark_layout.h"
#include "tracker/eval/run_fingerprint.h"

namespace exot {

struct SequenceJob {
    const DatasetSplit* split = nullptr;
    std::string out;  // the split's output folder: OUT, or OUT/<split> with several splits
    std::vector<const Sequence*> sequences;
};

// "a,b,..." or "@FILE" (one name per line, '#' lines skipped) -> the names. Throws
// std::invalid_argument for an unreadable list file or an empty selection.
std::vector<std::string> parse_sequence_selection(const std::string& spec);

// One job per split, in dataset order, holding the sequences named in `wanted` (all when it is
// empty). Throws std::invalid_argument naming a wanted sequence that is not under `root`.
std::vector<SequenceJob> select_sequence_jobs(const std::vector<DatasetSplit>& splits, const std::string& out,
                                              const std::vector<std::string>& wanted, const std::string& root);

// Removes from `jobs` the sequences whose result files are complete (the toolkits' "found
// results, skipping") and were made with the fingerprint `wanted` (the same weights file bytes
// and settings); an unreadable or partial result is run again. A complete result with another
// fingerprint is run again too, and `stale` receives "<seq>: <what differs>" for it. Returns
// how many were removed.
size_t drop_completed_sequences(std::vector<SequenceJob>& jobs, const RunFingerprint& wanted,
                                std::vector<std::string>& stale);

// The sequences of all jobs, in order.
std::vector<const Sequence*> job_sequences(const std::vector<SequenceJob>& jobs);

// Frames the sequences take (their whole length: every frame is at least read or skipped).
size_t total_frames(const std::vector<const Sequence*>& seqs);

}  // namespace exot
