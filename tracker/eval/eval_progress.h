// The progress line of `exot eval` on stderr: rewritten in place on a terminal, one line per
// finished sequence (or every 10 s) otherwise.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace exot {

// "m:ss" or "h:mm:ss"; "--:--" for a negative or non-finite number of seconds.
std::string clock_text(double seconds);

double seconds_since(std::chrono::steady_clock::time_point t);

class EvalProgress {
public:
    EvalProgress(size_t total_frames, size_t sequences);
    // `what` describes the current position; `force` prints even when printed recently.
    void update(size_t frames_done, const std::string& what, bool force);
    // Ends a line left open on a terminal.
    void finish();
    size_t sequences() const { return sequences_; }
    bool tty() const { return tty_; }

private:
    using Clock = std::chrono::steady_clock;
    size_t total_, sequences_;
    bool tty_ = false, dirty_ = false;
    Clock::time_point start_ = Clock::now(), last_ = Clock::time_point{};
};

}  // namespace exot
