#include "tracker/core/exit_decision.h"

namespace exot {

double ExitDecision::add(double score) {
    history_.push_back(score);
    if (static_cast<int>(history_.size()) > window_) history_.pop_front();
    double sum = 0;  // at most W terms: summing afresh avoids drift over long runs
    for (double s : history_) sum += s;
    average_ = sum / static_cast<double>(history_.size());
    if (average_ < threshold_) {
        ++below_;
        above_ = 0;
        if (!exit_ && below_ >= frames_on_) exit_ = true;
    } else {
        ++above_;
        below_ = 0;
        if (exit_ && above_ >= frames_off_) exit_ = false;
    }
    return average_;
}

}  // namespace exot
