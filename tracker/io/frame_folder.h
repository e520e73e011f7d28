// A folder of still frames as a sequence: its PNG/JPEG files in name order.
#pragma once

#include <string>
#include <vector>

namespace exot {

// True for names ending in .png, .jpg or .jpeg (any case).
bool is_frame_file_name(const std::string& name);

// Paths (dir + "/" + name) of the regular files in `dir` with a frame extension, sorted by
// file name (byte order, so zero-padded numbering sorts naturally). Other files and
// subfolders are ignored. Throws std::runtime_error if `dir` is missing, not a folder,
// unreadable, or holds no frame.
std::vector<std::string> list_frames(const std::string& dir);

}  // namespace exot
