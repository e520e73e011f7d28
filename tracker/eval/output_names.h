// Every file `exot eval` writes, by name, so that no two outputs can be the same file whatever
// the sequences are called (sequences "x" and "x_scores" both claim x_scores.txt; a sequence
// "summary" claims summary.txt).
#pragma once

#include <string>
#include <vector>

#include "tracker/eval/sequence_jobs.h"

namespace exot {

// The files of one run, each with the sequence (or "the summary", "--json") that writes it.
struct OutputFile {
    std::string path;   // lexically normal
    std::string owner;  // "sequence 'x'", "the summary", ...
};
std::vector<OutputFile> eval_output_files(const std::vector<SequenceJob>& jobs, const std::string& out,
                                          const std::string& json_path);

// Throws std::invalid_argument naming both owners when two outputs are one path, or one
// output's path is a folder another output needs.
void check_output_names(const std::vector<OutputFile>& files);

}  // namespace exot
