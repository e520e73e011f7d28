#include "tracker/eval/exit_events.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "tracker/io/json_writer.h"

namespace exot {

SequenceEvents exit_events(const std::vector<bool>& present, const std::vector<int>& exit) {
    if (present.size() != exit.size())
        throw std::invalid_argument("exit_events: " + std::to_string(exit.size()) + " exit flags for " +
                                    std::to_string(present.size()) + " frames");
    SequenceEvents e;
    const size_t n = present.size();
    size_t i = 0;
    while (i < n) {
        if (exit[i] < 0) {  // not tracked: no part of any run
            ++i;
            continue;
        }
        // The maximal run of tracked frames with the same ground truth starting at i.
        size_t j = i;
        while (j + 1 < n && exit[j + 1] >= 0 && present[j + 1] == present[i]) ++j;
        if (!present[i]) {
            Absence a;
            a.first = i;
            a.last = j;
            for (size_t k = i; k <= j; ++k)
                if (exit[k] == 1) {
                    a.detected = true;
                    a.delay = k - i;
                    break;
                }
            e.absences.push_back(a);
        } else {
            ++e.in_view_stretches;
            for (size_t k = i; k <= j; ++k) {
                if (exit[k] != 1) continue;
                FalseExit f;
                f.first = k;
                while (k + 1 <= j && exit[k + 1] == 1) ++k;
                f.last = k;
                e.false_exits.push_back(f);
            }
        }
        i = j + 1;
    }
    return e;
}

EventSummary summarize_events(const std::vector<const SequenceEvents*>& sequences) {
    EventSummary s;
    std::vector<double> delays;
    for (const SequenceEvents* q : sequences) {
        for (const Absence& a : q->absences) {
            ++s.absences;
            const bool is_long = a.frames() > kLongAbsenceFrames;
            s.long_absences += is_long;
            if (a.detected) {
                ++s.detected;
                delays.push_back(static_cast<double>(a.delay));
            } else {
                ++s.missed;
                s.long_missed += is_long;
            }
        }
        for (const FalseExit& f : q->false_exits) {
            ++s.false_exits;
            s.false_exit_frames += f.frames();
            s.longest_false_exit = std::max(s.longest_false_exit, f.frames());
        }
    }
    if (!delays.empty()) {
        std::sort(delays.begin(), delays.end());
        const size_t m = delays.size();
        s.median_delay = m % 2 ? delays[m / 2] : (delays[m / 2 - 1] + delays[m / 2]) / 2;
        s.max_delay = delays.back();
    }
    return s;
}

namespace {

std::string number_text(double v) { return std::isfinite(v) ? json_shortest(v) : "n/a"; }

std::string range_text(size_t first, size_t last) {
    return first == last ? std::to_string(first) : std::to_string(first) + "-" + std::to_string(last);
}

}  // namespace

std::string format_events(const std::vector<std::string>& names, const std::vector<const SequenceEvents*>& sequences,
                          const EventSummary& s) {
    std::string o =
        "exit events (an absence is detected when the flag is up on one of its frames; delay in frames from its "
        "first frame; false exit = flag up while the target is in view):\n";
    size_t w = 8;
    for (const std::string& n : names) w = std::max(w, n.size());
    for (size_t i = 0; i < sequences.size() && i < names.size(); ++i) {
        const SequenceEvents& e = *sequences[i];
        std::string line = "  " + names[i] + std::string(w - names[i].size(), ' ') + "  absences:";
        if (e.absences.empty()) line += " none";
        for (const Absence& a : e.absences) {
            line += " " + range_text(a.first, a.last) + " (" +
                    (a.detected ? "detected, delay " + std::to_string(a.delay) : std::string("missed")) + ")";
        }
        line += "; false exits:";
        if (e.false_exits.empty()) line += " none";
        for (const FalseExit& f : e.false_exits)
            line += " " + range_text(f.first, f.last) + " (" + std::to_string(f.frames()) + ")";
        o += line + "\n";
    }
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "events: %zu absences, %zu detected, %zu missed; delay median %s, max %s frames; %zu false exits "
                  "(%zu frames), longest %zu frames\n",
                  s.absences, s.detected, s.missed, number_text(s.median_delay).c_str(),
                  number_text(s.max_delay).c_str(), s.false_exits, s.false_exit_frames, s.longest_false_exit);
    o += buf;
    std::snprintf(buf, sizeof buf, "target: every absence longer than %zu frames detected: %s (%zu of %zu)\n",
                  kLongAbsenceFrames, s.all_long_detected() ? "PASS" : "FAIL", s.long_absences - s.long_missed,
                  s.long_absences);
    o += buf;
    std::snprintf(buf, sizeof buf, "target: median delay <= %s frames: %s (%s)\n", json_shortest(kMaxMedianDelay).c_str(),
                  s.median_delay_ok() ? "PASS" : "FAIL",
                  std::isfinite(s.median_delay) ? number_text(s.median_delay).c_str() : "no absence detected");
    o += buf;
    std::snprintf(buf, sizeof buf, "target: no false exit longer than %zu frames while in view: %s (longest %zu)\n",
                  kMaxFalseExitFrames, s.false_exits_ok() ? "PASS" : "FAIL", s.longest_false_exit);
    o += buf;
    return o;
}

std::string sequence_events_json(const SequenceEvents& e, const std::string& ind) {
    std::string o = "{\n" + ind + "\"absences\": [";
    for (size_t i = 0; i < e.absences.size(); ++i) {
        const Absence& a = e.absences[i];
        o += std::string(i ? ", " : "") + "{\"first\": " + std::to_string(a.first) +
             ", \"last\": " + std::to_string(a.last) + ", \"frames\": " + std::to_string(a.frames()) +
             ", \"detected\": " + (a.detected ? "true" : "false") +
             ", \"delay\": " + (a.detected ? std::to_string(a.delay) : std::string("null")) + "}";
    }
    o += "],\n" + ind + "\"false_exits\": [";
    for (size_t i = 0; i < e.false_exits.size(); ++i) {
        const FalseExit& f = e.false_exits[i];
        o += std::string(i ? ", " : "") + "{\"first\": " + std::to_string(f.first) +
             ", \"last\": " + std::to_string(f.last) + ", \"frames\": " + std::to_string(f.frames()) + "}";
    }
    o += "],\n" + ind + "\"in_view_stretches\": " + std::to_string(e.in_view_stretches) + "\n";
    return o + ind.substr(0, ind.size() >= 2 ? ind.size() - 2 : 0) + "}";
}

std::string event_summary_json(const EventSummary& s, const std::string& ind) {
    auto b = [](bool v) { return std::string(v ? "true" : "false"); };
    std::string o = "{\n";
    o += ind + "\"absences\": " + std::to_string(s.absences) + ",\n";
    o += ind + "\"detected\": " + std::to_string(s.detected) + ",\n";
    o += ind + "\"missed\": " + std::to_string(s.missed) + ",\n";
    o += ind + "\"median_delay\": " + json_shortest(s.median_delay) + ",\n";
    o += ind + "\"max_delay\": " + json_shortest(s.max_delay) + ",\n";
    o += ind + "\"false_exits\": " + std::to_string(s.false_exits) + ",\n";
    o += ind + "\"false_exit_frames\": " + std::to_string(s.false_exit_frames) + ",\n";
    o += ind + "\"longest_false_exit\": " + std::to_string(s.longest_false_exit) + ",\n";
    o += ind + "\"targets\": {\"long_absences_detected\": " + b(s.all_long_detected()) +
         ", \"median_delay\": " + b(s.median_delay_ok()) + ", \"false_exits\": " + b(s.false_exits_ok()) +
         ", \"long_absences\": " + std::to_string(s.long_absences) +
         ", \"long_missed\": " + std::to_string(s.long_missed) + "}\n";
    return o + ind.substr(0, ind.size() >= 2 ? ind.size() - 2 : 0) + "}";
}

}  // namespace exot
