// The pieces of a sharded evaluation without running the tracker: the shard assignment
// (disjoint, complete, balanced by frames, independent of the listing order), --shard
// parsing, the run fingerprint's text round trip and differences, and --sweep parsing.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/support/test_support.h"
#include "tracker/eval/eval_shards.h"
#include "tracker/eval/eval_sweep.h"
#include "tracker/eval/run_fingerprint.h"
#include "weights_format/key_value_text.h"

namespace {

// `n` sequences named s000.. with pseudo-random lengths 1..3000, in one split.
exot::DatasetSplit split_of(size_t n, uint32_t seed) {
    exot::DatasetSplit s;
    uint32_t r = seed;
    for (size_t i = 0; i < n; ++i) {
        r = r * 1664525u + 1013904223u;
        exot::Sequence q;
        char name[16];
        std::snprintf(name, sizeof name, "s%03zu", i);
        q.name = name;
        q.frames.assign(1 + (r >> 8) % 3000, "f.png");
        s.sequences.push_back(q);
    }
    return s;
}

std::vector<exot::SequenceJob> jobs_of(const exot::DatasetSplit& s) {
    exot::SequenceJob j;
    j.split = &s;
    for (const exot::Sequence& q : s.sequences) j.sequences.push_back(&q);
    return {j};
}

}  // namespace

TEST_CASE("shards: every sequence in exactly one part, balanced by frames, whatever the listing order") {
    const exot::DatasetSplit split = split_of(150, 7);
    const auto jobs = jobs_of(split);
    size_t longest = 0, total = 0;
    for (const exot::Sequence& q : split.sequences) longest = std::max(longest, q.size()), total += q.size();
    for (size_t n : {1u, 2u, 7u, 16u}) {
        const std::vector<size_t> part = exot::shard_assignment(jobs, n);
        REQUIRE(part.size() == 150);
        std::vector<size_t> load(n, 0);
        for (size_t i = 0; i < part.size(); ++i) {
            REQUIRE(part[i] < n);
            load[part[i]] += split.sequences[i].size();
        }
        // Greedy longest-first: no part exceeds another by more than one sequence's length.
        const auto [lo, hi] = std::minmax_element(load.begin(), load.end());
        CHECK(*hi - *lo <= longest);
        CHECK(*hi <= total / n + longest);
        // keep_shard over the N parts gives each sequence once.
        std::map<std::string, int> seen;
        for (size_t k = 0; k < n; ++k) {
            auto j = jobs;
            exot::keep_shard(j, exot::ShardSpec{k, n});
            for (const exot::Sequence* q : j[0].sequences) ++seen[q->name];
        }
        CHECK(seen.size() == 150);
        for (const auto& name_count : seen) CHECK_MESSAGE(name_count.second == 1, name_count.first);
        // The same names and lengths listed backwards: the same part for each name.
        exot::DatasetSplit reversed = split;
        std::reverse(reversed.sequences.begin(), reversed.sequences.end());
        const std::vector<size_t> part_r = exot::shard_assignment(jobs_of(reversed), n);
        for (size_t i = 0; i < 150; ++i) CHECK(part_r[149 - i] == part[i]);
    }
}

TEST_CASE("--shard K/N counts K from 0") {
    CHECK(exot::parse_shard("0/1").count == 1);
    const exot::ShardSpec s = exot::parse_shard("3/4");
    CHECK(s.index == 3);
    CHECK(s.count == 4);
    CHECK(exot_test::contains(exot_test::error_of<std::invalid_argument>([] { exot::parse_shard("4/4"); }),
                              "K counts from 0"));
    for (const char* bad : {"", "1", "/4", "1/", "a/4", "-1/4", "1/0", "1/4x", "1.5/4", "0/1000000"})
        CHECK_MESSAGE(!exot_test::error_of<std::invalid_argument>([&] { exot::parse_shard(bad); }).empty(), bad);
}

TEST_CASE("the run fingerprint: written, read back, and what differs") {
    exot::RunFingerprint f;
    f.weights = "fnv1a64:0123456789abcdef:42";
    f.settings = exot::ResolvedSettings{0.0025, 20, -1.4379124343395233, true, true, 1, 1, NAN};
    f.recorded = true;
    const std::string words = exot::fingerprint_words(f);
    CHECK(words ==
          "odin_epsilon=0.0025 exit_window=20 exit_threshold=-1.4379124343395233 exit_hold=1 odin=1 "
          "exit_frames_on=1 exit_frames_off=1 hold_threshold=exit_threshold precision=fp32 "
          "weights=fnv1a64:0123456789abcdef:42");
    const exot::RunFingerprint back = exot::parse_fingerprint(exot::split_key_value_words(words + " init_frame=3"));
    CHECK(back.recorded);
    CHECK(exot::fingerprint_differences(back, f).empty());
    exot::RunFingerprint g = f;
    g.settings.exit_threshold = 5;
    g.settings.odin = false;
    g.weights = "fnv1a64:fedcba9876543210:42";
    CHECK(exot::fingerprint_differences(f, g) ==
          "weights fnv1a64:0123456789abcdef:42 -> fnv1a64:fedcba9876543210:42, exit_threshold -1.4379124343395233 -> 5, "
          "odin 1 -> 0");
    // One ulp is a difference (the settings are compared exactly).
    g = f;
    g.settings.epsilon = std::nextafter(0.0025, 1.0);
    CHECK(exot::fingerprint_differences(f, g) == "odin_epsilon 0.0025 -> 0.0025000000000000005");
    // int8 results never pass for fp32 ones (nor the other way round).
    g = f;
    g.precision = exot::Precision::INT8;
    CHECK(exot::fingerprint_differences(f, g) == "precision fp32 -> int8");
    const exot::RunFingerprint back8 = exot::parse_fingerprint(exot::split_key_value_words(exot::fingerprint_words(g)));
    CHECK(back8.recorded);
    CHECK(back8.precision == exot::Precision::INT8);
    CHECK(exot::fingerprint_differences(back8, f) == "precision int8 -> fp32");
    // A line written before the precision was recorded (every run fp32 then) reads as fp32; a
    // precision this build does not know is never taken as matching.
    std::string no_precision = exot::fingerprint_words(f);
    no_precision.erase(no_precision.find(" precision=fp32"), 15);
    const exot::RunFingerprint before = exot::parse_fingerprint(exot::split_key_value_words(no_precision));
    CHECK(before.recorded);
    CHECK(exot::fingerprint_differences(before, f).empty());
    std::string unknown = exot::fingerprint_words(f);
    unknown.replace(unknown.find("precision=fp32"), 14, "precision=fp4");
    CHECK_FALSE(exot::parse_fingerprint(exot::split_key_value_words(unknown)).recorded);
    // A settings line without the fingerprint (older files) is never taken as matching.
    const exot::RunFingerprint old = exot::parse_fingerprint(
        exot::split_key_value_words("odin_epsilon=0.0025 exit_window=20 exit_threshold=-1.4379124343395233"));
    CHECK_FALSE(old.recorded);
    CHECK(exot_test::contains(exot::fingerprint_differences(old, f), "no fingerprint recorded"));
}

TEST_CASE("the weights fingerprint hashes the file's bytes") {
    const std::string a = exot_test::testdata_dir() + "/fingerprint_a.bin", b = exot_test::testdata_dir() + "/fingerprint_b.bin";
    exot_test::write_bytes(a, {'a'});
    exot_test::write_bytes(b, {});
    // FNV-1a 64 of "a" and of nothing (the offset basis), with the size.
    CHECK(exot::weights_fingerprint(a) == "fnv1a64:af63dc4c8601ec8c:1");
    CHECK(exot::weights_fingerprint(b) == "fnv1a64:cbf29ce484222325:0");
    CHECK_THROWS_AS(exot::weights_fingerprint(exot_test::testdata_dir() + "/no_such_file"), std::runtime_error);
}

TEST_CASE("--sweep: the combinations in order, and bad specs") {
    const auto s = exot::parse_sweep({"epsilon=0,0.005", "exit-threshold=0.5,0.6,0.7"});
    REQUIRE(s.size() == 6);
    CHECK(s[0].label == "epsilon=0,exit_threshold=0.5");
    CHECK(s[5].label == "epsilon=0.005,exit_threshold=0.7");
    const exot::TrackerOptions o = exot::apply_sweep_setting(exot::TrackerOptions{}, s[4]);
    CHECK(o.epsilon == 0.005);
    CHECK(o.exit_threshold == 0.6);
    CHECK(o.exit_window == exot::TrackerOptions{}.exit_window);
    CHECK(exot::parse_sweep({}).size() == 1);  // no sweep: one setting, the options as given
    for (const std::vector<std::string>& bad :
         std::vector<std::vector<std::string>>{{"phi=1"}, {"epsilon"}, {"epsilon="}, {"epsilon=-1"}, {"epsilon=x"},
                                               {"exit_window=0"}, {"exit_window=1.5"}, {"exit_hold=2"},
                                               {"epsilon=0", "epsilon=1"}, {"epsilon=0,0"}})
        CHECK_MESSAGE(!exot_test::error_of<std::invalid_argument>([&] { exot::parse_sweep(bad); }).empty(), bad[0]);
}
