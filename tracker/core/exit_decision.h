// The exit decision: the moving average of the perturbed OOD score over the last W frames
// (fewer at the start, as upstream), and exit = average < threshold.
#pragma once

#include <deque>

namespace exot {

class ExitDecision {
public:
    ExitDecision(int window = 20, double threshold = 0.55) : window_(window < 1 ? 1 : window), threshold_(threshold) {}
    // Adds a frame's score; returns the moving average including it.
    double add(double score);
    bool exit() const { return !history_.empty() && average_ < threshold_; }
    double average() const { return average_; }
    int window() const { return window_; }
    double threshold() const { return threshold_; }
    void reset() { history_.clear(); average_ = 0; }

private:
    int window_;
    double threshold_;
    std::deque<double> history_;
    double average_ = 0;
};

}  // namespace exot
