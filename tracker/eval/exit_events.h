// The exit flag judged event by event, as a robot experiences it: did the flag come up while
// the target was away, how late, and did it come up while the target was in view?
//
// Per sequence, over the frames the tracker ran on (after its initialisation frame; frames
// not tracked take no part and end any run, so absent frames before the first visible box,
// where nothing was tracked, are no absence):
// - an absence is a maximal run of frames whose ground truth says the target is absent (the
//   same test as the frame metrics: Sequence::present); an in-view stretch is a maximal run
//   of present frames.
// - An absence is detected when the flag is up on at least one of its own frames: the robot
//   needs to know while the target is away, so a flag raised only after the target is back
//   counts for nothing (no grace period). Its delay is the number of frames from its first
//   frame to its first flagged frame (0 = flagged on the first absent frame). An absence the
//   tracked frames end in is judged on the frames it has.
// - A false exit is a maximal run of flagged frames inside an in-view stretch. A flag raised
//   before an absence and kept into it counts twice, on purpose: its in-view part is a false
//   exit (the robot stopped while the target was still there) and the absence is detected with
//   delay 0. Likewise a flag kept after the target returns is a false exit of those frames.
//
// The summary pools the events of all sequences and checks the event targets a robot needs:
// every absence longer than 10 frames detected, median delay (over the detected absences)
// <= 5 frames, no false exit longer than 3 frames.
#pragma once

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace exot {

// Frame indices are those of the sequence (0 = its first frame), both ends included.
struct Absence {
    size_t first = 0, last = 0;
    bool detected = false;
    size_t delay = 0;  // frames from `first` to the first flagged frame; meaningful when detected
    size_t frames() const { return last - first + 1; }
};

struct FalseExit {
    size_t first = 0, last = 0;
    size_t frames() const { return last - first + 1; }
};

struct SequenceEvents {
    std::vector<Absence> absences;
    std::vector<FalseExit> false_exits;
    size_t in_view_stretches = 0;
};

// `present[i]`: the ground truth of frame i; `exit[i]`: the tracker's flag, 1 up, 0 down, -1 not
// tracked (the SequenceRun convention). Throws std::invalid_argument when the sizes differ.
SequenceEvents exit_events(const std::vector<bool>& present, const std::vector<int>& exit);

// The event targets, as pass/fail.
constexpr size_t kLongAbsenceFrames = 10;  // "every absence longer than 10 frames detected"
constexpr double kMaxMedianDelay = 5;      // "median delay <= 5 frames"
constexpr size_t kMaxFalseExitFrames = 3;  // "no false exit longer than 3 frames while in view"

struct EventSummary {
    size_t absences = 0, detected = 0, missed = 0;
    size_t long_absences = 0, long_missed = 0;  // absences longer than kLongAbsenceFrames
    double median_delay = NAN, max_delay = NAN;  // over the detected absences; NaN when none
    size_t false_exits = 0, false_exit_frames = 0, longest_false_exit = 0;
    bool all_long_detected() const { return long_missed == 0; }
    bool median_delay_ok() const { return std::isfinite(median_delay) && median_delay <= kMaxMedianDelay; }
    bool false_exits_ok() const { return longest_false_exit <= kMaxFalseExitFrames; }
};

EventSummary summarize_events(const std::vector<const SequenceEvents*>& sequences);

// Text: one line per sequence (its absences with detection and delay, its false exits), then
// the summary and the three targets as PASS/FAIL lines. `names` parallel to `sequences`.
std::string format_events(const std::vector<std::string>& names, const std::vector<const SequenceEvents*>& sequences,
                          const EventSummary& summary);

// JSON objects (no trailing newline; `ind` the indentation of the object's keys).
std::string sequence_events_json(const SequenceEvents& e, const std::string& ind);
std::string event_summary_json(const EventSummary& s, const std::string& ind);

}  // namespace exot
