// Whole-file text input and output: inputs are regular files of bounded size read with a
// limit (a device, FIFO or endless stream is refused at once), outputs are written
// complete-or-absent (tracker/io/atomic_file.h).
#pragma once

#include <cstddef>
#include <string>

namespace exot {

// Every text input of the project (options files, init.txt, ground truth, reference tables,
// sequence lists, eval result files) is at most this big: 64 MiB, a million-frame ground truth.
constexpr size_t kMaxTextFileBytes = size_t(64) << 20;

// Reads all of `path`. Throws std::runtime_error("PATH: ...") for a missing file, one that is
// not a regular file (checked on the opened file, opened without blocking: a FIFO with no
// writer is refused at once), one larger than `max_bytes`, or a read error. `what` names the
// kind of file in messages ("the options file").
std::string read_text_file(const std::string& path, const std::string& what, size_t max_bytes = kMaxTextFileBytes);

// Writes `text` to `path`, replacing it atomically; std::runtime_error naming the file on failure.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace exot
