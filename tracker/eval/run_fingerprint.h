// What produced a sequence's results: a fingerprint of the weights file's bytes and the
// tracker settings in effect. `exot eval` records it in the settings line of every
// <seq>_scores.txt (tracker/eval/eval_files.h); --resume keeps a result only when its
// fingerprint equals the run's, and --merge refuses results whose fingerprints differ.
#pragma once

#include <string>
#include <vector>

#include "tracker/core/tracking_loop.h"
#include "tracker/model/precision.h"

namespace exot {

struct RunFingerprint {
    std::string weights;  // weights_fingerprint() of the file; "" when not recorded
    ResolvedSettings settings;
    // The network's number format: int8 and fp32 results of the same weights are never mixed.
    Precision precision = Precision::FP32;
    bool recorded = false;  // all settings were read from a file (false for files without them)
};

// "fnv1a64:<16 hex digits>:<size in bytes>": FNV-1a (64 bit) over every byte of the file, so
// the same file gives the same fingerprint on every machine. Throws std::runtime_error naming
// a file it cannot read.
std::string weights_fingerprint(const std::string& path);

// The fingerprint a run with these weights, options and precision records.
RunFingerprint run_fingerprint(const std::string& weights_fp, const ExotConfig& config, const TrackerOptions& opt,
                               Precision precision);

// The key=value words of the scores file's settings line: odin_epsilon, exit_window,
// exit_threshold (shortest round-trip decimal), exit_hold, odin (0/1), exit_frames_on,
// exit_frames_off, hold_threshold, precision, weights.
std::string fingerprint_words(const RunFingerprint& f);
// Reads them back from the key=value pairs of that line; `recorded` says whether all were there
// (a line without precision= was written before it was recorded, when every run was fp32).
RunFingerprint parse_fingerprint(const std::vector<std::pair<std::string, std::string>>& words);

// What differs, one "key a -> b" item per setting ("" when they are equal); `a` is the
// recorded fingerprint, `b` the one compared with. Fields missing in `a` are named too.
std::string fingerprint_differences(const RunFingerprint& a, const RunFingerprint& b);

}  // namespace exot
