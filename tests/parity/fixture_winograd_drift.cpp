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
#include <cmath>
#include <cstdio>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "tests/support/clip_a.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/io/image_codec.h"
#include "tracker/io/reference_table.h"

using namespace exot;

namespace {

double relative_l2(const float* a, const float* ref, size_t n) {
    double d = 0, r = 0;
    for (size_t i = 0; i < n; ++i) {
        d += (double(a[i]) - ref[i]) * (double(a[i]) - ref[i]);
        r += double(ref[i]) * ref[i];
    }
    return std::sqrt(d / std::max(r, 1e-30));
}

void compare(Precision direct_p, Precision wino_p, double feat_bound, double score_bound) {
    const ReferenceTable ref = exot_test::clip_a_reference_frames();
    REQUIRE(ref.rows.size() == 31);
    TrackingLoop direct(ExotWeights::load(exot_test::seed1_weights(), direct_p));
    TrackingLoop wino(ExotWeights::load(exot_test::seed1_weights(), wino_p));
    const Image first = load_image(exot_test::clip_a_frame_path(0));
    direct.initialize(first, exot_test::clip_a_init_box());
    wino.initialize(first, exot_test::clip_a_init_box());
    const size_t feat_n = size_t(direct.network().search_tokens()) * direct.network().config().hidden_dim;
    double worst_feat = 0, worst_score = 0, worst_pert = 0, worst_box = 0, sum_box = 0;
    int exit_same = 0;
    for (size_t k = 0; k < ref.rows.size(); ++k) {
        const int frame = static_cast<int>(ref.at(k, "frame"));
        const Box state{ref.at(k, "crop_x"), ref.at(k, "crop_y"), ref.at(k, "crop_w"), ref.at(k, "crop_h")};
        const bool update = ref.at(k, "template_updated") != 0;
        const Image img = load_image(exot_test::clip_a_frame_path(frame));
        const FrameResult a = direct.track_from(img, state, update);
        const FrameResult b = wino.track_from(img, state, update);
        const double feat = relative_l2(wino.network().search_feat(), direct.network().search_feat(), feat_n);
        const double se = std::fabs(double(b.score) - a.score) / std::max(1.0, std::fabs(double(a.score)));
        const double pe =
            std::fabs(double(b.score_perturbed) - a.score_perturbed) / std::max(1.0, std::fabs(double(a.score_perturbed)));
        INFO(precision_name(wino_p) << " frame " << frame << ": feature " << feat << ", score " << a.score << " vs "
                                    << b.score << ", perturbed " << a.score_perturbed << " vs " << b.score_perturbed);
        CHECK(feat <= feat_bound);
        CHECK(se <= score_bound);
        CHECK(pe <= score_bound);
        CHECK(a.exit == b.exit);
        exit_same += a.exit == b.exit;
        worst_feat = std::max(worst_feat, feat);
        worst_score = std::max(worst_score, se);
        worst_pert = std::max(worst_pert, pe);
        worst_box = std::max(worst_box, exot_test::box_distance(a.box, b.box));
        sum_box += exot_test::box_distance(a.box, b.box);
    }
    std::printf("%s vs %s over %zu replayed frames: feature rel. L2 <= %.3g, score <= %.3g and perturbed score <= %.3g "
                "of max(1, |score|), exit decision identical on %d; box drift max %.1f px (mean %.1f)\n",
                precision_name(wino_p), precision_name(direct_p), ref.rows.size(), worst_feat, worst_score, worst_pert,
                exit_same, worst_box, sum_box / double(ref.rows.size()));
}

}  // namespace

TEST_CASE("fp32-fast (Winograd F(4,3)) against fp32 on the fixture clip (replayed crops)") {
    set_num_threads(std::min(2, hardware_threads()));
    compare(Precision::FP32, Precision::FP32_FAST, 1e-5, 1e-5);
    set_num_threads(1);
}

TEST_CASE("bf16-fast (Winograd F(2,3)) against bf16 on the fixture clip (replayed crops)") {
    if (!bf16_available()) {
        MESSAGE("skipped: this CPU (or the active ISA) has no AVX512_BF16");
        return;
    }
    set_num_threads(std::min(2, hardware_threads()));
    compare(Precision::BF16, Precision::BF16_FAST, 2e-2, 1e-2);
    set_num_threads(1);
}
