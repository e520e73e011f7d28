// The event report of the exit flag on hand-made sequences: absences, their detection and
// delay, false exits while in view, and the pooled summary with its targets. Strings: 'P' a
// present frame, 'A' an absent one; flags: '1' up, '0' down, '-' not tracked.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "tracker/eval/exit_events.h"

using namespace exot;

namespace {

SequenceEvents events(const std::string& truth, const std::string& flags) {
    REQUIRE(truth.size() == flags.size());
    std::vector<bool> present;
    std::vector<int> exit;
    for (char c : truth) present.push_back(c == 'P');
    for (char c : flags) exit.push_back(c == '1' ? 1 : c == '0' ? 0 : -1);
    return exit_events(present, exit);
}

}  // namespace

TEST_CASE("an absence flagged during it is detected with the delay to its first flagged frame") {
    //                     0123456789
    const SequenceEvents e = events("PPPAAAAPPP", "-000011000");
    REQUIRE(e.absences.size() == 1);
    CHECK(e.absences[0].first == 3);
    CHECK(e.absences[0].last == 6);
    CHECK(e.absences[0].frames() == 4);
    CHECK(e.absences[0].detected);
    CHECK(e.absences[0].delay == 2);  // first absent frame 3, first flag 5
    CHECK(e.false_exits.empty());
    CHECK(e.in_view_stretches == 2);
}

TEST_CASE("a flag raised only after the target is back detects nothing and is a false exit") {
    //                     0123456789
    const SequenceEvents e = events("PPPAAAPPPP", "-000000110");
    REQUIRE(e.absences.size() == 1);
    CHECK_FALSE(e.absences[0].detected);
    REQUIRE(e.false_exits.size() == 1);
    CHECK(e.false_exits[0].first == 7);
    CHECK(e.false_exits[0].last == 8);
    CHECK(e.false_exits[0].frames() == 2);
}

TEST_CASE("a flag raised before an absence and kept into it: an early false exit and a detection at delay 0") {
    //                     0123456789
    const SequenceEvents e = events("PPPPAAAPPP", "-011111100");
    REQUIRE(e.absences.size() == 1);
    CHECK(e.absences[0].detected);
    CHECK(e.absences[0].delay == 0);
    REQUIRE(e.false_exits.size() == 2);
    CHECK(e.false_exits[0].first == 2);  // frames 2-3, before the absence
    CHECK(e.false_exits[0].last == 3);
    CHECK(e.false_exits[1].first == 7);  // frame 7, the flag kept after the return
    CHECK(e.false_exits[1].last == 7);
}

TEST_CASE("absence at the start: frames before the initialisation frame are no absence") {
    // The tracker starts on the first visible frame (2); frames 0-1 were not tracked.
    const SequenceEvents e = events("AAPPAAP", "---0010");
    REQUIRE(e.absences.size() == 1);
    CHECK(e.absences[0].first == 4);
    CHECK(e.absences[0].delay == 1);
    // A sequence never visible is never tracked: no events at all.
    const SequenceEvents none = events("AAAA", "----");
    CHECK(none.absences.empty());
    CHECK(none.false_exits.empty());
    CHECK(none.in_view_stretches == 0);
}

TEST_CASE("absence at the end: judged on the frames it has") {
    CHECK(events("PPPAAA", "-00001").absences.at(0).detected);
    CHECK(events("PPPAAA", "-00001").absences.at(0).delay == 2);
    CHECK(events("PPPAAA", "-00000").absences.at(0).detected == false);
    CHECK(events("PPPAAA", "-00000").absences.at(0).last == 5);
}

TEST_CASE("adjacent absences split by one visible frame are two events; a flag bridging them is a false exit") {
    //                     0123456789
    const SequenceEvents e = events("PPAAAPAAAP", "-011111110");
    REQUIRE(e.absences.size() == 2);
    CHECK(e.absences[0].first == 2);
    CHECK(e.absences[0].last == 4);
    CHECK(e.absences[0].delay == 0);
    CHECK(e.absences[1].first == 6);
    CHECK(e.absences[1].last == 8);
    CHECK(e.absences[1].delay == 0);
    REQUIRE(e.false_exits.size() == 1);
    CHECK(e.false_exits[0].first == 5);  // up through the one visible frame between them
    CHECK(e.false_exits[0].last == 5);
    CHECK(e.in_view_stretches == 3);
    // Absent frames back to back are one absence (maximal runs).
    CHECK(events("PAAAAP", "-00100").absences.size() == 1);
}

TEST_CASE("an untracked frame ends a run") {
    const SequenceEvents e = events("PPAA-AAP", "-001-000");
    REQUIRE(e.absences.size() == 2);
    CHECK(e.absences[0].detected);
    CHECK_FALSE(e.absences[1].detected);
}

TEST_CASE("several false exits in one in-view stretch") {
    //                     0123456789
    const SequenceEvents e = events("PPPPPPPPPP", "-101101110");
    CHECK(e.absences.empty());
    REQUIRE(e.false_exits.size() == 3);
    CHECK(e.false_exits[0].frames() == 1);
    CHECK(e.false_exits[1].frames() == 2);
    CHECK(e.false_exits[2].frames() == 3);
    CHECK(e.false_exits[2].first == 6);
}

TEST_CASE("mismatched sizes are refused") {
    CHECK_THROWS_AS(exit_events({true, false}, {0}), std::invalid_argument);
}

TEST_CASE("the summary pools sequences, medians the detected delays and checks the targets") {
    // Sequence a: a 12-frame absence detected at delay 1, a 3-frame false exit.
    const std::string ta = "PP" + std::string(12, 'A') + "PPPPP";
    const std::string fa = "-0" + std::string("01") + std::string(10, '1') + "01110";
    // Sequence b: a 4-frame absence missed, a 11-frame absence detected at delay 10 (its last frame).
    const std::string tb = "PPAAAAPP" + std::string(11, 'A') + "P";
    const std::string fb = "-0000000" + std::string(10, '0') + "10";
    const SequenceEvents a = events(ta, fa), b = events(tb, fb);
    const EventSummary s = summarize_events({&a, &b});
    CHECK(s.absences == 3);
    CHECK(s.detected == 2);
    CHECK(s.missed == 1);
    CHECK(s.long_absences == 2);  // 12 and 11 frames; the 4-frame one is not long
    CHECK(s.long_missed == 0);
    CHECK(s.all_long_detected());
    CHECK(s.median_delay == 5.5);  // delays {1, 10}
    CHECK(s.max_delay == 10);
    CHECK_FALSE(s.median_delay_ok());
    CHECK(s.false_exits == 1);
    CHECK(s.longest_false_exit == 3);
    CHECK(s.false_exits_ok());  // 3 is not longer than 3
    const std::string text = format_events({"a", "b"}, {&a, &b}, s);
    CHECK(text.find("a         absences: 2-13 (detected, delay 1); false exits: 15-17 (3)") != std::string::npos);
    CHECK(text.find("b         absences: 2-5 (missed) 8-18 (detected, delay 10); false exits: none") != std::string::npos);
    CHECK(text.find("target: every absence longer than 10 frames detected: PASS (2 of 2)") != std::string::npos);
    CHECK(text.find("target: median delay <= 5 frames: FAIL (5.5)") != std::string::npos);
    CHECK(text.find("target: no false exit longer than 3 frames while in view: PASS (longest 3)") != std::string::npos);

    // A long absence missed, a 4-frame false exit, nothing detected: every target fails.
    const SequenceEvents c = events("PP" + std::string(11, 'A') + "PPPPPP", "-0" + std::string(11, '0') + "011110");
    const EventSummary f = summarize_events({&c});
    CHECK_FALSE(f.all_long_detected());
    CHECK(std::isnan(f.median_delay));
    CHECK_FALSE(f.median_delay_ok());
    CHECK(f.longest_false_exit == 4);
    CHECK_FALSE(f.false_exits_ok());
    const std::string json = event_summary_json(f, "  ");
    CHECK(json.find("\"median_delay\": null") != std::string::npos);
    CHECK(json.find("\"long_absences_detected\": false") != std::string::npos);
}
