// int8 against fp32 on trained weights: the demo model on the held-out sequences, replayed on
// the fp32 run's crops (tests/support/demo_drift.h says how and why), at the int8 kernel level
// this run has (EXOT_ISA picks it; CI runs it at each).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "engine/cpu_features.h"
#include "kernels/gemm/gemm_int8.h"
#include "tests/support/demo_drift.h"

using namespace exot;

TEST_CASE("int8 drift against fp32 on the demo model, replayed on the fp32 crops") {
    try {
        require_precision(Precision::INT8);
    } catch (const std::runtime_error& e) {
        MESSAGE("skipped: " << e.what());
        return;
    }
    MESSAGE("int8 kernel level: " << std::string(isa_name(int8_kernel_level())));
    const exot_test::DemoDrift d = exot_test::demo_drift_against_fp32(Precision::INT8);
    // Measured (shortcut projections and the feature projection in fp32, 3x3 convolutions on one
    // code per input map): at avx512 and avxvnni box median 0.11 px, p95 0.78 px, S(x) median
    // 0.8%, S(x_hat) median 2.0%, 1 exit decision differs, box AUC +0.02 and exit AUROC -0.11
    // points; at avx2 (7-bit weights for vpmaddubsw) S(x) 5.3%, S(x_hat) 5.8%, 2 decisions, AUC
    // +0.02 and AUROC -0.04 points. Bounds with margin, and the 1.5 points for AUC and
    // AUROC on the same crops.
    const bool seven_bit = int8_kernel_level() == Isa::Avx2;
    CHECK(d.box_median <= 1.0);
    CHECK(d.box_p95 <= 3.0);
    CHECK(d.plain_median <= (seven_bit ? 8e-2 : 2e-2));
    CHECK(d.perturbed_median <= (seven_bit ? 8e-2 : 3e-2));
    CHECK(d.exit_differs <= d.frames / 50);
    CHECK(std::abs(d.auc_test - d.auc_fp32) <= 0.015);
    CHECK(std::abs(d.auroc_test - d.auroc_fp32) <= 0.015);
}
