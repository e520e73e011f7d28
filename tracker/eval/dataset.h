// Annotated sequences for calibration and evaluation: frame paths plus one ground-truth box
// per frame, read from the TREK-150 layout or from a single folder of frames.
//
// A ground-truth line is 4 numbers x,y,w,h (top-left and size in frame pixels) separated by
// commas, tabs or spaces (any mix, repeated separators allowed). The target counts as absent
// in a frame when its box has w <= 0 or h <= 0 (this covers TREK-150's -1,-1,-1,-1) or any
// coordinate that is NaN or infinite ("nan" parses).
#pragma once

#include <string>
#include <vector>

#include "tracker/core/box.h"

namespace exot {

struct Sequence {
    std::string name;
    std::vector<std::string> frames;  // in playback order
    std::vector<Box> ground_truth;    // ground_truth[i] belongs to frames[i]

    size_t size() const { return frames.size(); }
    bool present(size_t i) const { return box_present(ground_truth.at(i)); }
    // Index of the first frame whose box is present, or size() when there is none.
    size_t first_present() const;
};

// Parses a ground-truth file. Trailing blank lines are ignored; any other line that is not
// exactly 4 numbers is an error naming the file and line (std::runtime_error).
std::vector<Box> read_ground_truth(const std::string& path);

// True when `dir` holds a ground-truth file (groundtruth_rect.txt or groundtruth.txt).
bool is_sequence_folder(const std::string& dir);

// The sub-folders of `dir`, in name order; std::runtime_error when it cannot be read.
std::vector<std::string> sorted_subfolders(const std::string& dir);

// The sequence folders directly below `root` or one level deeper (grouped by category, as
// TREK-150 and RMOT-223 ship them), in name order; `name` is "seq" or "group/seq".
struct SequenceFolder {
    std::string dir, name;
};
std::vector<SequenceFolder> find_sequence_folders(const std::string& root);

// The ground truth in `dir` (groundtruth_rect.txt, else groundtruth.txt); empty when `dir` is ""
// or has neither. Throws as read_ground_truth for an unreadable one.
std::vector<Box> read_ground_truth_beside(const std::string& dir);

// One sequence folder: frames from DIR/img/ when that folder exists (TREK-150, OTB), else
// from DIR itself (data/demo_clip, the fixtures' clip_a), in file-name order (list_frames);
// boxes from DIR/groundtruth_rect.txt, else DIR/groundtruth.txt. `name` defaults to the
// folder's name. Throws std::runtime_error for a missing folder, a missing or unparsable
// ground-truth file, or a line count that differs from the frame count.
Sequence read_sequence(const std::string& dir, const std::string& name = "");

// A TREK-150 root: every sub-folder that is a sequence folder, in name order; a sub-folder
// that is not one is searched one level further (TREK-150 groups sequences by participant,
// ROOT/P01/P01-P01_01-...), and such sequences are named "P01/P01-P01_01-...". Throws
// std::runtime_error for a missing root or one without any sequence.
std::vector<Sequence> read_trek150(const std::string& root);

// `path` itself when it is a sequence folder, else read_trek150(path).
std::vector<Sequence> read_dataset(const std::string& path);

}  // namespace exot
