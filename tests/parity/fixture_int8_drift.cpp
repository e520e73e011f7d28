// int8 against fp32 on clip_a, both replayed on the reference's crop states and template
// updates, so every frame sees the same crop in both precisions, at the int8 kernel level of
// this run (EXOT_ISA picks it; CI runs it at avx512, avx2 and avxvnni):
//   - the bottleneck feature of the search crop within 2e-2 relative L2 error on every frame, the
//     bound set for int8 (measured 1.87% at avx512 and avxvnni: the shortcut projections and the
//     feature projection in fp32, the 3x3 convolutions on one code per input map; 2.73% when
//     every convolution was int8 with per-row codes, see backbone.cpp and conv2d_int8.h); 4e-2
//     at the avx2 level, whose weights keep 7 bits (measured 3.1%);
//   - the OOD score and its perturbed version within 2e-2 (avx2: 4e-2) of max(1, |fp32 score|)
//     on every frame (measured 1.34% and 1.39%; avx2 3.1% and 3.2%), and the same exit
//     decision on every frame.
// The boxes and the confidence are reported, not bounded, for the reason the bf16 test gives
// (fixture_bf16_drift.cpp: the seed-1 transformer amplifies feature differences about 20x).
// Skipped (with a message) when this CPU cannot run int8 at the active ISA.
#include "tests/parity/fixture_main.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "kernels/gemm/gemm_int8.h"
#include "tests/support/precision_drift.h"
#include "tracker/model/precision.h"

using namespace exot;

TEST_CASE("int8 drift against fp32 on the fixture clip (replayed crops)") {
    try {
        require_precision(Precision::INT8);
    } catch (const std::runtime_error& e) {
        MESSAGE("skipped: " << e.what());
        return;
    }
    std::printf("int8 kernel level: %s\n", isa_name(int8_kernel_level()));
    set_num_threads(std::min(2, hardware_threads()));
    // The AVX2 level's weights keep 7 bits (vpmaddubsw's int16 pair sums): measured 3.1% feature
    // and 3.2% score error there, against 1.9% and 1.4% with 8-bit weights.
    const bool seven_bit = int8_kernel_level() == Isa::Avx2;
    const exot_test::DriftBounds bounds{seven_bit ? 4e-2 : 2e-2, seven_bit ? 4e-2 : 2e-2};
    const exot_test::DriftReport r = exot_test::compare_on_clip_a(Precision::FP32, Precision::INT8, bounds);
    CHECK(r.exit_same == r.frames);
    set_num_threads(1);
}
