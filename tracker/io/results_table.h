// The per-frame results file of `exot track` (results.tsv): a header row, then one row per
// frame including the initialisation frame.
#pragma once

#include <cstdio>
#include <string>

#include "tracker/core/tracking_loop.h"

namespace exot {

class ResultsWriter {
public:
    // Throws std::runtime_error if the file cannot be created.
    explicit ResultsWriter(const std::string& path);
    ~ResultsWriter();
    ResultsWriter(const ResultsWriter&) = delete;
    ResultsWriter& operator=(const ResultsWriter&) = delete;
    void write(const FrameResult& r);

private:
    std::string path_;
    std::FILE* f_ = nullptr;
};

// One human-readable line for the terminal table.
std::string format_frame_line(const FrameResult& r);
const char* frame_table_header();

}  // namespace exot
