// The per-sequence result files of `exot eval`, in the tracking toolkits' layout so their own
// analysis scripts can read them too:
//
//   OUT/<seq>.txt              one "x,y,w,h" line per frame (frames before the initialisation
//                              frame, where nothing was tracked: -1,-1,-1,-1)
//   OUT/<seq>_scores.txt       '#' header lines (the first holds the key=value fingerprint of
//                              the weights and settings, tracker/eval/run_fingerprint.h), then
//                              one "conf,score,score_perturbed,score_avg,exit" line per frame;
//                              exit is 1 (the tracker says absent), 0, or -1 for frames not
//                              tracked (their scores are nan)
//   OUT/times/<seq>_time.txt   seconds of compute per frame (0 when not tracked), as the
//                              TREK-150 toolkit keeps them
//
// A sequence named "P01/P01-..." lands in OUT/P01/. Files are written under a temporary
// name and renamed, the scores file last, so a sequence whose scores file exists is complete.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "tracker/core/box.h"
#include "tracker/eval/run_fingerprint.h"

namespace exot {

struct SequenceRun {
    std::vector<Box> boxes;  // one per frame
    std::vector<float> conf, score, score_perturbed, score_avg;
    std::vector<int> exit;        // 1 exit, 0 on target, -1 not tracked
    std::vector<double> seconds;  // compute time per frame
    size_t init_frame = 0;        // the frame the tracker was initialised on
    RunFingerprint fingerprint;   // the weights and settings that produced it (ODIN step, phi, window ...)

    size_t size() const { return boxes.size(); }
    // Appends one frame (all series together).
    void add(const Box& box, float conf, float score, float score_perturbed, float score_avg, int exit, double seconds);
};

std::string run_boxes_path(const std::string& out_dir, const std::string& name);
std::string run_scores_path(const std::string& out_dir, const std::string& name);
std::string run_times_path(const std::string& out_dir, const std::string& name);

// Writes the three files (creating folders). Throws std::runtime_error naming the file.
void write_sequence_run(const std::string& out_dir, const std::string& name, const SequenceRun& run);

// Reads them back; `frames` is the expected line count. Throws std::runtime_error naming the
// file and line for a missing file, a malformed line or a wrong count.
SequenceRun read_sequence_run(const std::string& out_dir, const std::string& name, size_t frames);

}  // namespace exot
