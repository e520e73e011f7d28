#include "tests/support/precision_drift.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <doctest/doctest.h>

#include "tests/support/clip_a.h"
#include "tests/support/test_support.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/io/image_codec.h"

namespace exot_test {

namespace {

double relative_l2(const float* a, const float* ref, size_t n) {
    double d = 0, r = 0;
    for (size_t i = 0; i < n; ++i) {
        d += (double(a[i]) - ref[i]) * (double(a[i]) - ref[i]);
        r += double(ref[i]) * ref[i];
    }
    return std::sqrt(d / std::max(r, 1e-30));
}

double score_error(float value, float base) {
    return std::fabs(double(value) - base) / std::max(1.0, std::fabs(double(base)));
}

}  // namespace

DriftReport compare_on_clip_a(exot::Precision base_p, exot::Precision test_p, const DriftBounds& bounds) {
    using namespace exot;
    const ReferenceTable ref = clip_a_reference_frames();
    REQUIRE(ref.rows.size() == 31);
    TrackingLoop base(ExotWeights::load(seed1_weights(), base_p));
    TrackingLoop test(ExotWeights::load(seed1_weights(), test_p));
    const Image first = load_image(clip_a_frame_path(0));
    base.initialize(first, clip_a_init_box());
    test.initialize(first, clip_a_init_box());
    const size_t feat_n = size_t(base.network().search_tokens()) * base.network().config().hidden_dim;

    DriftReport r;
    double box_sum = 0;
    for (size_t k = 0; k < ref.rows.size(); ++k) {
        const int frame = static_cast<int>(ref.at(k, "frame"));
        const Box state{ref.at(k, "crop_x"), ref.at(k, "crop_y"), ref.at(k, "crop_w"), ref.at(k, "crop_h")};
        const bool update = ref.at(k, "template_updated") != 0;
        const Image img = load_image(clip_a_frame_path(frame));
        const FrameResult a = base.track_from(img, state, update);
        const FrameResult b = test.track_from(img, state, update);
        const double feat = relative_l2(test.network().search_feat(), base.network().search_feat(), feat_n);
        const double se = score_error(b.score, a.score), pe = score_error(b.score_perturbed, a.score_perturbed);
        INFO(precision_name(test_p) << " frame " << frame << ": feature " << feat << ", score " << a.score << " vs "
                                    << b.score << ", perturbed " << a.score_perturbed << " vs " << b.score_perturbed);
        CHECK(std::isfinite(b.score_perturbed));
        CHECK(feat <= bounds.feature);
        CHECK(se <= bounds.score);
        CHECK(pe <= bounds.score);
        CHECK(a.exit == b.exit);
        r.exit_same += a.exit == b.exit;
        r.feature = std::max(r.feature, feat);
        r.score = std::max(r.score, se);
        r.perturbed = std::max(r.perturbed, pe);
        r.box_max = std::max(r.box_max, box_distance(a.box, b.box));
        r.conf_max = std::max(r.conf_max, std::fabs(double(a.conf) - b.conf));
        box_sum += box_distance(a.box, b.box);
        ++r.frames;
    }
    r.box_mean = box_sum / r.frames;
    std::printf("%s vs %s over %d replayed frames: feature rel. L2 <= %.3g, score <= %.3g and perturbed score <= %.3g "
                "of max(1, |score|), exit decision identical on %d; box drift max %.1f px (mean %.1f), conf drift max "
                "%.3f\n",
                precision_name(test_p), precision_name(base_p), r.frames, r.feature, r.score, r.perturbed, r.exit_same,
                r.box_max, r.box_mean, r.conf_max);
    return r;
}

}  // namespace exot_test
