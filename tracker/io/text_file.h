// Whole-file text output for reports and summaries.
#pragma once

#include <string>

namespace exot {

// Writes `text` to `path`, replacing it; std::runtime_error "PATH: cannot write" on failure.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace exot
