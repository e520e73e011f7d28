// `exot eval`'s event report on data/demo with the demo model: every absence and false exit it
// prints (text and --json "events") is checked against events found here, frame by frame, from
// the result files eval wrote and the ground truth; shards merged give the same events.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/cli_runner.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/test_support.h"
#include "tracker/eval/dataset.h"
#include "tracker/eval/eval_files.h"

namespace fs = std::filesystem;
using namespace exot_test;

namespace {

const ScratchDir scratch("eval_events_cli");
const std::string kDemo = std::string(EXOT_SOURCE_DIR) + "/data/demo";
const std::string kModel = std::string(EXOT_SOURCE_DIR) + "/models/exot-s.exot";

// The events of one sequence as the text report and the JSON spell them, found the plain way:
// frame by frame, an absence starts where an absent tracked frame follows a present or untracked
// one, a false exit where a flagged present frame follows an unflagged or absent one.
struct Expected {
    std::string text;                // "absences: ...; false exits: ..."
    std::vector<std::string> json;   // one object per absence and false exit
    int absences = 0, detected = 0, false_exits = 0, longest = 0;
};

Expected expected_events(const exot::Sequence& seq, const exot::SequenceRun& run) {
    Expected e;
    std::string abs, fe;
    const size_t n = seq.size();
    auto tracked = [&](size_t i) { return i > run.init_frame && run.exit[i] >= 0; };
    for (size_t i = 0; i < n; ++i) {
        if (!tracked(i)) continue;
        const bool starts_absence = !seq.present(i) && (i == 0 || !tracked(i - 1) || seq.present(i - 1));
        if (starts_absence) {
            size_t last = i, first_flag = n;
            while (last + 1 < n && tracked(last + 1) && !seq.present(last + 1)) ++last;
            for (size_t k = i; k <= last; ++k)
                if (run.exit[k] == 1 && first_flag == n) first_flag = k;
            const std::string range = std::to_string(i) + (last > i ? "-" + std::to_string(last) : "");
            ++e.absences;
            if (first_flag < n) ++e.detected;
            abs += " " + range + " (" + (first_flag < n ? "detected, delay " + std::to_string(first_flag - i) : "missed") + ")";
            e.json.push_back("{\"first\": " + std::to_string(i) + ", \"last\": " + std::to_string(last) +
                             ", \"frames\": " + std::to_string(last - i + 1) + ", \"detected\": " +
                             (first_flag < n ? "true" : "false") + ", \"delay\": " +
                             (first_flag < n ? std::to_string(first_flag - i) : "null") + "}");
        }
        const bool flagged_in_view = seq.present(i) && run.exit[i] == 1;
        const bool starts_false_exit =
            flagged_in_view && (!tracked(i - 1) || !seq.present(i - 1) || run.exit[i - 1] != 1);
        if (starts_false_exit) {
            size_t last = i;
            while (last + 1 < n && tracked(last + 1) && seq.present(last + 1) && run.exit[last + 1] == 1) ++last;
            ++e.false_exits;
            e.longest = std::max(e.longest, int(last - i + 1));
            fe += " " + std::to_string(i) + (last > i ? "-" + std::to_string(last) : "") + " (" +
                  std::to_string(last - i + 1) + ")";
            e.json.push_back("{\"first\": " + std::to_string(i) + ", \"last\": " + std::to_string(last) +
                             ", \"frames\": " + std::to_string(last - i + 1) + "}");
        }
    }
    e.text = "absences:" + (abs.empty() ? std::string(" none") : abs) + "; false exits:" + (fe.empty() ? " none" : fe);
    return e;
}

// Every "events" object of a JSON file, in order.
std::vector<std::string> events_blocks(const std::string& json) {
    std::vector<std::string> v;
    for (size_t at = json.find("\"events\": {"); at != std::string::npos; at = json.find("\"events\": {", at + 1)) {
        size_t depth = 0, k = at + 10;
        for (; k < json.size(); ++k) {
            if (json[k] == '{') ++depth;
            if (json[k] == '}' && --depth == 0) break;
        }
        v.push_back(json.substr(at, k - at + 1));
    }
    return v;
}

}  // namespace

TEST_CASE("eval's event report on data/demo agrees with the events found frame by frame in its result files") {
    REQUIRE(file_exists(kModel));
    const std::string out = scratch.path() + "/run", json = scratch.path() + "/run.json";
    std::string text;
    const std::string common = " --weights " + quoted(kModel) + " --dataset trek150 --root " + quoted(kDemo) +
                               " --no-plots --threads 1";
    REQUIRE(run_exot("eval" + common + " --out " + quoted(out) + " --json " + quoted(json), &text) == 0);
    INFO(text);
    const std::string js = read_text(json);
    const std::string summary = read_text(out + "/summary.txt");
    CHECK(contains(summary, "exit events ("));  // the report is in summary.txt too, under the table

    int absences = 0, detected = 0, false_exits = 0, longest = 0;
    const std::vector<exot::Sequence> seqs = exot::read_dataset(kDemo);
    REQUIRE(seqs.size() == 4);
    for (const exot::Sequence& s : seqs) {
        const exot::SequenceRun run = exot::read_sequence_run(out, s.name, s.size());
        const Expected e = expected_events(s, run);
        INFO(s.name << ": " << e.text);
        CHECK(contains(text, s.name));
        // the sequence's line: its name padded, then the events
        bool found = false;
        std::istringstream lines(text);
        for (std::string l; std::getline(lines, l);)
            if (l.rfind("  " + s.name + " ", 0) == 0 && contains(l, "absences:"))
                found = l.substr(l.find("absences:")) == e.text;
        CHECK(found);
        for (const std::string& obj : e.json) CHECK(contains(js, obj));
        absences += e.absences, detected += e.detected, false_exits += e.false_exits;
        longest = std::max(longest, e.longest);
    }
    CHECK(absences > 0);  // data/demo has absences: the test checks something
    CHECK(contains(text, "events: " + std::to_string(absences) + " absences, " + std::to_string(detected) +
                             " detected, " + std::to_string(absences - detected) + " missed"));
    CHECK(contains(js, "\"absences\": " + std::to_string(absences) + ","));
    CHECK(contains(js, "\"longest_false_exit\": " + std::to_string(longest) + ","));
    CHECK(contains(text, std::to_string(false_exits) + " false exits"));
    CHECK(contains(text, "target: every absence longer than 10 frames detected: "));
    CHECK(contains(text, "target: median delay <= 5 frames: "));
    CHECK(contains(text, std::string("target: no false exit longer than 3 frames while in view: ") +
                             (longest <= 3 ? "PASS" : "FAIL")));
    const std::vector<std::string> blocks = events_blocks(js);
    CHECK(blocks.size() == seqs.size() + 1);  // overall and one per sequence

    // Two shards and the merge: the same events, in the text and the JSON.
    const std::string sharded = scratch.path() + "/shards", mjson = scratch.path() + "/merged.json";
    std::string o;
    for (int k = 0; k < 2; ++k)
        REQUIRE(run_exot("eval" + common + " --out " + quoted(sharded) + " --shard " + std::to_string(k) + "/2", &o) == 0);
    REQUIRE(run_exot("eval --merge " + quoted(sharded) + common + " --json " + quoted(mjson), &o) == 0);
    CHECK(events_blocks(read_text(mjson)) == blocks);
    const std::string merged_summary = read_text(sharded + "/summary.txt");
    CHECK(merged_summary.substr(merged_summary.find("exit events (")) == summary.substr(summary.find("exit events (")));
}
