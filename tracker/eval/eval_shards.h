// `exot eval --shard K/N`: the K-th of N disjoint parts of the selected sequences, so that N
// machines (a Slurm array job, tools/slurm/) can share one evaluation.
//
// The parts are balanced by frame count and depend only on the sequences' names and lengths:
// all sequences of all splits, most frames first (ties by split, then name), each given to
// the part with the fewest frames so far (the lowest index on ties). Every machine computes
// the same parts from the same data, whatever its file system's listing order or core count.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "tracker/eval/sequence_jobs.h"

namespace exot {

struct ShardSpec {
    size_t index = 0;  // K, counted from 0 (as SLURM_ARRAY_TASK_ID for --array=0-(N-1))
    size_t count = 1;  // N
};

// "K/N" with 0 <= K < N <= 100000; std::invalid_argument with the rule otherwise.
ShardSpec parse_shard(const std::string& spec);

// The part of every sequence: parts[i] is the shard index of job_sequences(jobs)[i].
std::vector<size_t> shard_assignment(const std::vector<SequenceJob>& jobs, size_t count);

// Keeps in `jobs` only the sequences of shard `s` (jobs keep their order and folders).
void keep_shard(std::vector<SequenceJob>& jobs, ShardSpec s);

}  // namespace exot
