// The exit decision: the moving average of the perturbed OOD score over the last W frames
// (fewer at the start, as upstream), and exit = average < threshold. Optional hysteresis: the
// flag goes up only after `frames_on` consecutive frames below the threshold and down only
// after `frames_off` consecutive frames at or above it (1 and 1, the default, is upstream's
// frame-by-frame rule).
#pragma once

#include <deque>

namespace exot {

class ExitDecision {
public:
    ExitDecision(int window = 20, double threshold = 0.55, int frames_on = 1, int frames_off = 1)
        : window_(window < 1 ? 1 : window),
          threshold_(threshold),
          frames_on_(frames_on < 1 ? 1 : frames_on),
          frames_off_(frames_off < 1 ? 1 : frames_off) {}
    // Adds a frame's score; returns the moving average including it.
    double add(double score);
    bool exit() const { return exit_; }
    double average() const { return average_; }
    int window() const { return window_; }
    double threshold() const { return threshold_; }
    int frames_on() const { return frames_on_; }
    int frames_off() const { return frames_off_; }
    void reset() {
        history_.clear();
        average_ = 0;
        exit_ = false;
        below_ = above_ = 0;
    }

private:
    int window_;
    double threshold_;
    int frames_on_, frames_off_;
    std::deque<double> history_;
    double average_ = 0;
    bool exit_ = false;
    int below_ = 0, above_ = 0;  // consecutive frames below / at or above the threshold
};

}  // namespace exot
