// `exot track --control stdin|FIFO`: line commands that re-target a running tracker without
// restarting the process. A thread reads the lines; the frame loop takes what arrived before
// each frame.
//   init x,y,w,h   start again on the next frame with the target at that box
//   reset          start again on the next frame at the last init box (the run's first box)
//   quit           end the run as at the end of the source (summary, plot, end record)
// Empty lines and lines starting with '#' are ignored.
#pragma once

#include <atomic>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tracker/core/box.h"

namespace exot {

struct ControlCommand {
    enum Kind { Init, Reset, Quit, Invalid } kind = Invalid;
    Box box;            // Init
    std::string text;   // the line as received
    std::string error;  // Invalid: why
};

// One line -> a command; Invalid with the reason for anything else. Blank and comment lines
// give Kind Invalid with an empty error (to be ignored).
ControlCommand parse_control_command(const std::string& line);

class ControlChannel {
public:
    // "stdin" or a FIFO path (opened read-write, so it neither blocks waiting for a writer nor
    // ends when a writer closes). Throws std::runtime_error when the path cannot be opened or
    // is a regular file.
    explicit ControlChannel(const std::string& source);
    ~ControlChannel();
    ControlChannel(const ControlChannel&) = delete;
    ControlChannel& operator=(const ControlChannel&) = delete;

    // The commands received since the last call, in order.
    std::vector<ControlCommand> take();
    const std::string& source() const { return source_; }

private:
    void read_loop();

    std::string source_;
    int fd_ = -1;
    bool own_fd_ = false;
    std::atomic<bool> stop_{false};
    std::mutex mu_;
    std::vector<ControlCommand> pending_;
    std::thread reader_;
};

}  // namespace exot
