#include "tracker/eval/eval_merge.h"

#include <filesystem>
#include <optional>
#include <stdexcept>

#include "tracker/eval/eval_files.h"
#include "tracker/io/atomic_file.h"
#include "tracker/io/text_file.h"

namespace exot {
namespace fs = std::filesystem;
namespace {

// The complete result of `name` in `dir`, or nothing (missing, partial or unreadable).
std::optional<SequenceRun> complete_result(const std::string& dir, const Sequence& s) {
    if (!fs::exists(run_scores_path(dir, s.name))) return std::nullopt;
    try {
        return read_sequence_run(dir, s.name, s.size());
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

void copy_result(const std::string& from, const std::string& to, const std::string& name) {
    // The scores file last: as write_sequence_run, its presence means the others are complete.
    for (auto path : {run_boxes_path, run_times_path, run_scores_path}) {
        const fs::path src = path(from, name), dst = path(to, name);
        std::error_code ec;
        fs::create_directories(dst.parent_path(), ec);
        if (ec) throw std::runtime_error(dst.string() + ": cannot create its folder (" + ec.message() + ")");
        // Bounded read of a regular file, complete-or-absent write (tracker/io/atomic_file.h).
        write_file_atomically(dst.string(), read_text_file(src.string(), "shard result"));
    }
}

}  // namespace

RunFingerprint gather_shard_results(const std::vector<SequenceJob>& jobs, const std::string& out,
                                    const std::vector<std::string>& extra_folders, const RunFingerprint* wanted) {
    std::vector<std::string> missing;
    std::optional<RunFingerprint> common;
    std::string common_from;
    for (const SequenceJob& j : jobs) {
        const std::string sub = j.out.substr(out.size());  // "" or "/<split>"
        for (const Sequence* s : j.sequences) {
            const std::string what = (j.split->name.empty() ? "" : j.split->name + "/") + s->name;
            std::optional<SequenceRun> kept;
            std::string kept_from;
            std::vector<std::string> folders = {out};
            folders.insert(folders.end(), extra_folders.begin(), extra_folders.end());
            for (const std::string& f : folders) {
                const std::optional<SequenceRun> r = complete_result(f + sub, *s);
                if (!r) continue;
                if (!r->fingerprint.recorded)
                    throw std::runtime_error("--merge: " + f + sub + "/" + s->name +
                                             "_scores.txt has no fingerprint of its weights and settings "
                                             "(written by an older exot?): run that sequence again");
                if (kept) {
                    const std::string diff = fingerprint_differences(kept->fingerprint, r->fingerprint);
                    if (!diff.empty())
                        throw std::runtime_error("--merge: sequence " + what + " is in " + kept_from + " and in " + f +
                                                 " with different settings (" + diff + "); keep one of them");
                    continue;
                }
                kept = r;
                kept_from = f;
            }
            if (!kept) {
                missing.push_back(what);
                continue;
            }
            if (!common) {
                common = kept->fingerprint;
                common_from = what;
            } else if (const std::string diff = fingerprint_differences(*common, kept->fingerprint); !diff.empty()) {
                throw std::runtime_error("--merge: sequences " + common_from + " and " + what +
                                         " were made with different weights or settings (" + diff + ")");
            }
            if (wanted)
                if (const std::string diff = fingerprint_differences(kept->fingerprint, *wanted); !diff.empty())
                    throw std::runtime_error("--merge: sequence " + what + " was made with other weights or settings "
                                             "than the ones given (" + diff + ")");
            if (kept_from != out) copy_result(kept_from + sub, j.out, s->name);
        }
    }
    if (!missing.empty()) {
        std::string list;
        for (size_t i = 0; i < missing.size() && i < 10; ++i) list += (i ? ", " : "") + missing[i];
        if (missing.size() > 10) list += ", ...";
        throw std::runtime_error("--merge: " + std::to_string(missing.size()) + " sequence" +
                                 (missing.size() == 1 ? " has" : "s have") + " no complete results in " + out +
                                 (extra_folders.empty() ? "" : " or the folders given") + ": " + list +
                                 " (a shard that has not finished or failed: run it again with --resume)");
    }
    return common ? *common : RunFingerprint{};
}

}  // namespace exot
