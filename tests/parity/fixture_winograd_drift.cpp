// Winograd against direct convolution on clip_a with the seed-1 ST50, both replayed on the
// reference's crop states and template updates (every frame sees the same crop in both):
//   - fp32-fast (F(4,3)) against fp32 (the parity mode): the bottleneck feature of the search
//     crop within 1e-5 relative L2, the OOD score and the perturbed score within 1e-5 of
//     max(1, |score|) (measured: 9.3e-7 and 9.4e-7), the same exit decision on every frame;
//   - bf16-fast (F(2,3)) against bf16 (where AVX512_BF16 runs): within 2e-2 and 1e-2, the bf16
//     drift test's bounds.
// Boxes are reported, not bounded (see fixture_bf16_drift.cpp: on these synthetic weights the
// soft-argmax of near-flat corner maps jumps for input changes of 1e-3).
#include "tests/parity/fixture_main.h"

#include <algorithm>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "tests/support/precision_drift.h"

using namespace exot;
using exot_test::compare_on_clip_a;

TEST_CASE("fp32-fast (Winograd F(4,3)) against fp32 on the fixture clip (replayed crops)") {
    set_num_threads(std::min(2, hardware_threads()));
    compare_on_clip_a(Precision::FP32, Precision::FP32_FAST, {1e-5, 1e-5});
    set_num_threads(1);
}

TEST_CASE("bf16-fast (Winograd F(2,3)) against bf16 on the fixture clip (replayed crops)") {
    if (!bf16_available()) {
        MESSAGE("skipped: this CPU (or the active ISA) has no AVX512_BF16");
        return;
    }
    set_num_threads(std::min(2, hardware_threads()));
    compare_on_clip_a(Precision::BF16, Precision::BF16_FAST, {2e-2, 1e-2});
    set_num_threads(1);
}
