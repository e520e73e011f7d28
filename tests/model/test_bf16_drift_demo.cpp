// bf16 against fp32 on trained weights: the demo model on the held-out sequences, replayed on
// the fp32 run's crops (tests/support/demo_drift.h says how and why).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>

#include "engine/cpu_features.h"
#include "tests/support/demo_drift.h"

using namespace exot;

TEST_CASE("bf16 drift against fp32 on the demo model, replayed on the fp32 crops") {
    if (!bf16_available()) {
        MESSAGE("skipped: this CPU has no AVX512_BF16");
        return;
    }
    const exot_test::DemoDrift d = exot_test::demo_drift_against_fp32(Precision::BF16);
    CHECK(d.box_median <= 1.0);
    CHECK(d.box_p95 <= 3.0);
    CHECK(d.plain_median <= 2e-2);  // measured 0.8% and 1.0% when written: bounds with margin
    CHECK(d.perturbed_median <= 2e-2);
    // On the same crops box AUC -0.06 and exit AUROC -0.24 points (measured).
    CHECK(std::abs(d.auc_test - d.auc_fp32) <= 0.015);
    CHECK(std::abs(d.auroc_test - d.auroc_fp32) <= 0.015);
}
