// Refusing an output that is one of the run's inputs (`track --weights w.exot --out w.exot`
// would destroy the model while it is read), or two outputs that are the same file.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace exot {

// (option, path) pairs, e.g. {"--weights", "w.exot"}; empty paths are skipped.
using NamedPaths = std::vector<std::pair<std::string, std::string>>;

// True when both exist and are the same file or folder (same device and inode, so links and
// other spellings of a path are caught), or when the paths are lexically the same.
bool same_path(const std::string& a, const std::string& b);

// Throws std::invalid_argument "--out w.exot is also --weights: ..." when an output is the same
// file or folder as an input or as another output.
void refuse_outputs_over_inputs(const NamedPaths& outputs, const NamedPaths& inputs);

}  // namespace exot
