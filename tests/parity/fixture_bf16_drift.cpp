// bf16 against fp32 on clip_a, both replayed on the reference's crop states and template
// updates, so every frame sees the same crop in both precisions:
//   - the bottleneck feature of the search crop (what the transformer and the OOD head read)
//     within 2e-2 relative L2 error on every frame (bf16 operands are rounded to 2^-9);
//   - the OOD score and its perturbed version within 1e-2 of max(1, |fp32 score|) on every
//     frame, and the same exit decision on every frame.
// The boxes and the confidence are reported, not bounded: with the synthetic seed-1 weights the
// transformer amplifies a feature difference about 20x and the soft-argmax of its near-flat
// corner maps then moves by many pixels (fp32 itself moves as far for an input change of 1e-3;
// the test reports that too), so no reduced precision can hold a 1 px bound on this checkpoint.
// Skipped (with a message) on a CPU without AVX512_BF16.
#include "tests/parity/fixture_main.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "tests/support/clip_a.h"
#include "tests/support/precision_drift.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/io/reference_table.h"
#include "tracker/io/image_codec.h"

using namespace exot;

using exot_test::compare_on_clip_a;

namespace {

double box_px(const FrameResult& a, const FrameResult& b) { return exot_test::box_distance(a.box, b.box); }

}  // namespace

TEST_CASE("bf16 drift against fp32 on the fixture clip (replayed crops)") {
    if (!bf16_available()) {
        MESSAGE("skipped: this CPU (or the active ISA) has no AVX512_BF16");
        return;
    }
    set_num_threads(std::min(2, hardware_threads()));
    const ReferenceTable ref = exot_test::clip_a_reference_frames();
    REQUIRE(ref.rows.size() == 31);
    compare_on_clip_a(Precision::FP32, Precision::BF16, {2e-2, 1e-2});

    // For scale: fp32 against itself with the first frames' search crops scaled by (1 + 1e-3 u),
    // u uniform in [-1, 1] (about a quarter of bf16's rounding).
    TrackingLoop noisy(ExotWeights::load(exot_test::seed1_weights(), Precision::FP32));
    TrackingLoop clean(ExotWeights::load(exot_test::seed1_weights(), Precision::FP32));
    const Image first = load_image(exot_test::clip_a_frame_path(0));
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    TrackingLoop::TestHooks hooks;
    const int S = clean.network().config().search_size;
    hooks.pre_search = [&](ExotNetwork& n) {
        float* x = n.search_input();
        for (int i = 0; i < S * S * 3; ++i) x[i] *= 1.f + 1e-3f * u(rng);
    };
    noisy.set_test_hooks(hooks);
    noisy.initialize(first, exot_test::clip_a_init_box());
    clean.initialize(first, exot_test::clip_a_init_box());
    double noise_box = 0;
    for (size_t k = 0; k < 5; ++k) {
        const Box state{ref.at(k, "crop_x"), ref.at(k, "crop_y"), ref.at(k, "crop_w"), ref.at(k, "crop_h")};
        const Image img = load_image(exot_test::clip_a_frame_path(static_cast<int>(ref.at(k, "frame"))));
        noise_box = std::max(noise_box, box_px(clean.track_from(img, state, false), noisy.track_from(img, state, false)));
    }
    std::printf("fp32 with the search crop perturbed by 1e-3 (5 frames): box drift max %.1f px\n", noise_box);
    CHECK(noise_box > 0);   // the hook did perturb the input
    set_num_threads(1);
}
