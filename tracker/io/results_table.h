// The per-frame results file of `exot track` (results.tsv): a header row, then one row per
// frame including the initialisation frame. The rows go to a temporary beside the file
// (tracker/io/atomic_file.h) that commit() renames into place: an existing results.tsv is
// replaced only by a complete one, never by a run that failed to start or a cut row.
#pragma once

#include <string>

#include "tracker/io/atomic_file.h"

#include "tracker/core/tracking_loop.h"

namespace exot {

class ResultsWriter {
public:
    // Throws std::runtime_error if the temporary cannot be created (or `path` is not a regular file).
    explicit ResultsWriter(const std::string& path);
    // Throws std::runtime_error naming the file when the row cannot be written.
    void write(const FrameResult& r);
    // The rows written so far become `path`; throws std::runtime_error naming it on failure.
    void commit() { file_.commit(); }

private:
    AtomicFile file_;
};

// One human-readable line for the terminal table.
std::string format_frame_line(const FrameResult& r);
const char* frame_table_header();

}  // namespace exot
