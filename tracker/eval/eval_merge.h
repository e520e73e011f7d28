// `exot eval --merge OUT`: the evaluation of results that shards (--shard K/N, on one or many
// machines) wrote, checked before anything is computed from them.
//
// Each selected sequence must have complete result files in OUT or in one of the extra
// result folders (e.g. shard outputs copied back from nodes without a shared file system);
// a sequence found only in an extra folder is copied into OUT, so OUT then holds every
// sequence's files and the report is computed from OUT exactly as a single run does. Refused,
// with a message naming the sequences and folders:
// - a sequence without complete results anywhere;
// - a sequence with results in two folders made with different fingerprints;
// - sequences made with different weights or settings (tracker/eval/run_fingerprint.h), or
//   a fingerprint other than `wanted` when the caller gives one;
// - results without a recorded fingerprint.
#pragma once

#include <string>
#include <vector>

#include "tracker/eval/run_fingerprint.h"
#include "tracker/eval/sequence_jobs.h"

namespace exot {

// `out` is the OUT the jobs' folders are in (OUT or OUT/<split>); an extra folder is laid out
// the same way. Returns the fingerprint every result shares. Throws std::runtime_error.
RunFingerprint gather_shard_results(const std::vector<SequenceJob>& jobs, const std::string& out,
                                    const std::vector<std::string>& extra_folders, const RunFingerprint* wanted);

}  // namespace exot
