// The exit metrics on small hand-made score lists; every expected value is worked out by
// hand in the comments. The upstream-metric numbers were also checked against numpy.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "tracker/eval/calibration.h"
#include "tracker/eval/exit_metrics.h"

using namespace exot;

namespace {
std::vector<double> range(int a, int b) {  // a, a+1, ..., b
    std::vector<double> v;
    for (int i = a; i <= b; ++i) v.push_back(i);
    return v;
}
}  // namespace

TEST_CASE("AUROC is the Mann-Whitney statistic with ties counted half") {
    // Perfect separation: all 4 * 2 pairs have present > absent -> 8 / 8.
    CHECK(auroc({0.9, 0.8, 0.7, 0.6}, {0.3, 0.2}) == 1.0);
    // Reversed: no pair wins -> 0.
    CHECK(auroc({0.1, 0.2}, {0.5, 0.6, 0.7}) == 0.0);
    // present {0.5, 0.4, 0.4, 0.1}, absent {0.4, 0.2, 0.0}, 12 pairs:
    //   0.5 beats all three                    -> 3
    //   0.4 ties 0.4 (0.5), beats 0.2 and 0.0  -> 2.5   (twice)
    //   0.1 beats only 0.0                     -> 1
    //   U = 3 + 2.5 + 2.5 + 1 = 9 -> 9 / 12 = 0.75
    CHECK(auroc({0.5, 0.4, 0.4, 0.1}, {0.4, 0.2, 0.0}) == 0.75);
    // All equal: every pair a tie -> 0.5.
    CHECK(auroc({1, 1}, {1, 1, 1}) == 0.5);
    // Order of the inputs does not matter.
    CHECK(auroc({0.1, 0.4, 0.5, 0.4}, {0.0, 0.4, 0.2}) == 0.75);
    CHECK(std::isnan(auroc({}, {1.0})));
    CHECK(std::isnan(auroc({1.0}, {})));
    CHECK_THROWS_AS(auroc({NAN}, {1.0}), std::invalid_argument);
}

TEST_CASE("present_threshold keeps ceil(tpr * P) present scores at or above it") {
    // 1..20: k = ceil(0.95 * 20) = 19 -> the 19th largest = 2; #{>= 2} = 19 = 95%.
    CHECK(present_threshold(range(1, 20)) == 2.0);
    // 1..21: k = ceil(19.95) = 20 -> the 20th largest = 2; #{>= 2} = 20/21 = 95.2%.
    CHECK(present_threshold(range(1, 21)) == 2.0);
    // 1..10: k = ceil(9.5) = 10 -> the smallest, 1 (TPR 100%: 9/10 would be below 95%).
    CHECK(present_threshold(range(1, 10)) == 1.0);
    // 1..100 shuffled order is irrelevant: k = 95 -> the 95th largest = 6.
    std::vector<double> h = range(1, 100);
    std::swap(h[0], h[77]);
    std::swap(h[5], h[99]);
    CHECK(present_threshold(h) == 6.0);
    // Ties: {5, 5, 5, 5, 1} at tpr 0.5: k = ceil(2.5) = 3 -> 5, which keeps 4/5.
    CHECK(present_threshold({5, 5, 5, 5, 1}, 0.5) == 5.0);
    CHECK(present_threshold({3.5}) == 3.5);  // k = ceil(0.95) = 1
    CHECK(std::isnan(present_threshold({})));
    CHECK_THROWS_AS(present_threshold({1.0}, 0.0), std::invalid_argument);
    CHECK_THROWS_AS(present_threshold({1.0}, 1.5), std::invalid_argument);
}

TEST_CASE("TPR and FPR at a threshold count scores >= phi as present, as the tracker does") {
    const std::vector<double> present = range(1, 20), absent = {0, 1.5, 2, 3, 25};
    // phi = 2.5: present 3..20 = 18/20 = 0.9; absent {3, 25} = 2/5 = 0.4.
    Rates r = rates_at(present, absent, 2.5);
    CHECK(r.threshold == 2.5);
    CHECK(r.tpr == 0.9);
    CHECK(r.fpr == 0.4);
    // phi = 2 (equality counts as present): present 2..20 = 19/20; absent {2, 3, 25} = 3/5.
    r = rates_at(present, absent, 2.0);
    CHECK(r.tpr == 0.95);
    CHECK(r.fpr == 0.6);
    // FPR at 95% TPR uses phi = present_threshold = 2 -> the same numbers.
    r = fpr_at_tpr(present, absent);
    CHECK(r.threshold == 2.0);
    CHECK(r.tpr == 0.95);
    CHECK(r.fpr == 0.6);
    // The moving-average rule: exit = avg < phi, so at phi = 2 the frame scoring exactly 2 stays.
    CHECK(rates_at({2.0}, {}, 2.0).tpr == 1.0);
    CHECK(std::isnan(rates_at({2.0}, {}, 2.0).fpr));
    CHECK(std::isnan(rates_at({}, {2.0}, 2.0).tpr));
    CHECK(std::isnan(fpr_at_tpr({}, {1.0}).fpr));
}

TEST_CASE("split_by_presence keeps frame order") {
    std::vector<double> p, a;
    split_by_presence({0.9, 0.8, 0.3, 0.7, 0.2, 0.6}, {true, true, false, true, false, true}, p, a);
    CHECK(p == std::vector<double>{0.9, 0.8, 0.7, 0.6});
    CHECK(a == std::vector<double>{0.3, 0.2});
    CHECK_THROWS_AS(split_by_presence({1.0}, {true, false}, p, a), std::invalid_argument);
}

TEST_CASE("upstream metric: swapped sets give AUROC 0 for a perfect detector") {
    // Frames: 0.9 P, 0.8 P, 0.3 A, 0.7 P, 0.2 A, 0.6 P. Upstream's in = absent = [0.3, 0.2],
    // out = present = [0.9, 0.8, 0.7, 0.6] (frame order; its sort is a no-op).
    // Walk (tp = 2, fp = 4): 0.9 < 0.3? no -> k=1 (tp 1); 0.9 < 0.2? no -> k=2 (tp 0);
    // in used up -> fp counts 3, 2, 1, 0; n = 0 -> neg_threshold = out[-1] = 0.6.
    // tp = [2,1,0,0,0,0,0], fp = [4,4,4,3,2,1,0].
    // |tp/2 - 0.95| = [0.05, 0.45, 0.95, ...] -> j = 0 -> TNR = 1 - 4/4 = 0.
    // tpr = [1, 1, .5, 0, 0, 0, 0, 0, 0], 1 - fpr = [0, 0, 0, 0, .25, .5, .75, 1, 1]: the
    // steps where tpr falls have 1 - fpr = 0, so the area is 0.
    const std::vector<double> present = {0.9, 0.8, 0.7, 0.6}, absent = {0.3, 0.2};
    const UpstreamOodMetrics m = upstream_fpr_auroc(present, absent);
    CHECK(m.tp == std::vector<long>{2, 1, 0, 0, 0, 0, 0});
    CHECK(m.fp == std::vector<long>{4, 4, 4, 3, 2, 1, 0});
    CHECK(m.tnr == 0.0);
    CHECK(m.auroc == 0.0);
    CHECK(m.neg_threshold == 0.6);
    CHECK(auroc(present, absent) == 1.0);  // ours, on the same frames
}

TEST_CASE("upstream metric walks in frame order; sort_first sorts as intended") {
    // in = absent = [0.5, 0.1], out = present = [0.2, 0.9, 0.4] (frame order).
    // Walk (tp 2, fp 3): 0.2 < 0.5 -> n=1 (fp 2); 0.9 < 0.5? no -> k=1 (tp 1);
    // 0.9 < 0.1? no -> k=2 (tp 0); in used up -> fp 1, 0. n = 1 -> neg_threshold = out[0] = 0.2.
    // tp = [2,2,1,0,0,0], fp = [3,2,2,2,1,0]; argmin |tp/2 - .95| = 0 -> TNR = 1 - 3/3 = 0.
    // tpr = [1, 1,1,.5,0,0,0, 0], 1 - fpr = [0, 0,1/3,1/3,1/3,2/3,1, 1]:
    // trapz = (-.5)(1/3 + 1/3)/2 + (-.5)(1/3 + 1/3)/2 = -1/3 -> AUROC 1/3
    // (numpy prints 0.33333333333333337; the same float operations give the same bits).
    const std::vector<double> present = {0.2, 0.9, 0.4}, absent = {0.5, 0.1};
    UpstreamOodMetrics m = upstream_fpr_auroc(present, absent);
    CHECK(m.tp == std::vector<long>{2, 2, 1, 0, 0, 0});
    CHECK(m.fp == std::vector<long>{3, 2, 2, 2, 1, 0});
    CHECK(m.neg_threshold == 0.2);
    CHECK(m.tnr == 0.0);
    CHECK(m.auroc == 0.33333333333333337);
    // Sorted: in = [0.1, 0.5], out = [0.2, 0.4, 0.9]:
    // 0.2 < 0.1? no -> k=1 (tp 1); 0.2 < 0.5 -> n=1 (fp 2); 0.4 < 0.5 -> n=2 (fp 1);
    // 0.9 < 0.5? no -> k=2 (tp 0); fp -> 0. n = 2 -> neg_threshold = out[1] = 0.4.
    // tp = [2,1,1,1,0,0], fp = [3,3,2,1,1,0]; area: tpr falls .5 at 1 - fpr = 0 and again at
    // 1 - fpr = 2/3 -> 1/2 * 2/3 = 1/3 = P(absent > present) (2 of 6 pairs), = 1 - our 2/3.
    m = upstream_fpr_auroc(present, absent, true);
    CHECK(m.tp == std::vector<long>{2, 1, 1, 1, 0, 0});
    CHECK(m.fp == std::vector<long>{3, 3, 2, 1, 1, 0});
    CHECK(m.neg_threshold == 0.4);
    CHECK(m.auroc == doctest::Approx(1.0 / 3).epsilon(1e-15));
    CHECK(auroc(present, absent) == doctest::Approx(2.0 / 3).epsilon(1e-15));
}

TEST_CASE("upstream TNR at 95% TPR of its in set") {
    // in = absent = 1..20 (ascending), out = present = [0.5, 30].
    // 0.5 < 1 -> n=1 (fp 1); then every in score is <= 30 -> k counts up, tp 19, 18, ..., 0;
    // then fp -> 0. tp = [20,20,19,...,1,0,0], fp = [2,1,1,...,1,0].
    // |tp/20 - 0.95| is 0 at tp = 19 (index 2): TNR = 1 - fp[2]/2 = 1 - 1/2 = 0.5.
    // neg_threshold = out[n-1] = out[0] = 0.5. AUROC = P(absent > present) = 20/40 = 0.5
    // (numpy: 0.49999999999999994 from the 1/20 steps).
    std::vector<double> absent = range(1, 20);
    const UpstreamOodMetrics m = upstream_fpr_auroc({0.5, 30}, absent);
    REQUIRE(m.tp.size() == 23);
    CHECK(m.tp[2] == 19);
    CHECK(m.fp[2] == 1);
    CHECK(m.tnr == 0.5);
    CHECK(m.neg_threshold == 0.5);
    CHECK(m.auroc == 0.49999999999999994);
    // Empty sets: upstream fails or returns nothing; here everything is NaN.
    const UpstreamOodMetrics e = upstream_fpr_auroc({1.0}, {});
    CHECK(std::isnan(e.auroc));
    CHECK(std::isnan(e.tnr));
    CHECK(std::isnan(e.neg_threshold));
    CHECK(e.tp.empty());
}

TEST_CASE("upstream metric on 20 frames: frame order changes the area") {
    // Frames (P = present, A = absent):
    //  .31P .77P .12A .95P .48A .66P .05A .81P .29P .58A .91P .14A .73P .37P .62P .88P .21A .54P .69P .43A
    // in = absent = [.12 .48 .05 .58 .14 .21 .43], out = present = [.31 .77 .95 .66 .81 .29 .91 .73 .37
    // .62 .88 .54 .69]. Walk (tp 7, fp 13): .31 < .12? no -> tp 6; .31 < .48 -> fp 12; then .77
    // is >= every remaining in score -> tp 5, 4, 3, 2, 1, 0; then fp 11 .. 0. n = 1 ->
    // neg_threshold = out[0] = .31. tp/7 closest to .95 at j = 0 -> TNR = 1 - 13/13 = 0.
    // Area: tpr drops by 1/7 six times while 1 - fpr = 1 - 12/13 = 1/13 -> 6/91 (= 0.0659...;
    // numpy: 0.06593406593406588, summed over 22 terms in its 8-accumulator order).
    // Sorted, it would be P(absent > present) = (3 + 4 + 3) / 91; ours is 81/91.
    const std::vector<double> present = {.31, .77, .95, .66, .81, .29, .91, .73, .37, .62, .88, .54, .69};
    const std::vector<double> absent = {.12, .48, .05, .58, .14, .21, .43};
    const UpstreamOodMetrics m = upstream_fpr_auroc(present, absent);
    CHECK(m.tp == std::vector<long>{7, 6, 6, 5, 4, 3, 2, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0});
    CHECK(m.fp == std::vector<long>{13, 13, 12, 12, 12, 12, 12, 12, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0});
    CHECK(m.neg_threshold == .31);
    CHECK(m.tnr == 0.0);
    CHECK(m.auroc == 0.06593406593406588);
    CHECK(upstream_fpr_auroc(present, absent, true).auroc == doctest::Approx(10.0 / 91).epsilon(1e-14));
    CHECK(auroc(present, absent) == doctest::Approx(81.0 / 91).epsilon(1e-15));
}

TEST_CASE("numpy_sum follows numpy's pairwise order") {
    // Fewer than 8 terms: left to right. 1e16 + 1 rounds back to 1e16 (spacing 2, tie to even).
    const double few[3] = {1e16, 1, 1};
    CHECK(numpy_sum(few, 3) == 1e16);
    // 9 terms: 8 accumulators ((1e16+1)+(1+1)) + ((1+1)+(1+1)) = (1e16 + 2) + 4, then + 1:
    // 1e16 + 7 is a tie between 1e16 + 6 and 1e16 + 8 -> even mantissa -> 1e16 + 8
    // (numpy: 1.0000000000000008e+16; a left-to-right sum gives 1e16).
    const double nine[9] = {1e16, 1, 1, 1, 1, 1, 1, 1, 1};
    CHECK(numpy_sum(nine, 9) == 1.0000000000000008e16);
    // More than 128 terms: split in halves (multiples of 8); 300 ones sum exactly anyway.
    std::vector<double> ones(300, 1.0);
    CHECK(numpy_sum(ones.data(), ones.size()) == 300.0);
    CHECK(numpy_sum(nullptr, 0) == 0.0);
}

TEST_CASE("epsilon choice: argmax of the mean score, first on ties, halved on request") {
    const std::vector<double> grid = {0.0025, 0.005, 0.01, 0.02};
    EpsilonChoice c = pick_epsilon(grid, {1.0, 2.0, 2.0, 1.5}, false);
    CHECK(c.best == 1);
    CHECK(c.best_epsilon == 0.005);
    CHECK(c.epsilon == 0.005);
    c = pick_epsilon(grid, {1.0, 2.0, 2.0, 1.5}, true);
    CHECK(c.epsilon == 0.0025);
    c = pick_epsilon(grid, {NAN, -3.0, -1.0, NAN}, false);  // NaN never wins
    CHECK(c.best == 2);
    CHECK_THROWS_AS(pick_epsilon(grid, {NAN, NAN, NAN, NAN}, false), std::invalid_argument);
    CHECK_THROWS_AS(pick_epsilon(grid, {1.0}, false), std::invalid_argument);
}
