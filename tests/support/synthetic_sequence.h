// A TREK-150-style sequence folder for the end-to-end evaluation tests: `img/00000001.png`, ...
// drawn with synthetic_frames.h (a checker square over a noisy gradient) and its
// `groundtruth_rect.txt` (x,y,w,h per frame, -1,-1,-1,-1 where the target is out of view).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace exot_test {

struct SyntheticSequence {
    int frames = 10;
    int width = 96, height = 72;
    uint32_t seed = 1;       // of the background noise
    int side = 16;           // the target square's side
    std::function<int(int)> x = [](int i) { return 20 + 3 * i; };  // target top-left per frame
    std::function<int(int)> y = [](int) { return 24; };
    std::function<bool(int)> visible = [](int) { return true; };  // false: no square, -1 line
    bool omit_first_gt_line = false;  // as RMOT-223 files without a line for the first frame
};

// Writes the sequence into `dir` (created); throws std::runtime_error when a file cannot be written.
void write_trek_sequence(const std::string& dir, const SyntheticSequence& s);

}  // namespace exot_test
