// All 31 frames of clip_a, replayed on the reference's crop states and template updates:
// every output box within 2e-4 of the crop size of the reference, conf and score within 1e-4
// (scores relative to max(1, |ref|)). Free-running agreement is reported, not asserted: a
// trajectory is chaotic (a 1e-4 difference can flip a round() in the crop).
#include "tests/parity/fixture_main.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "tests/support/clip_a.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/io/reference_table.h"
#include "tracker/io/image_codec.h"

using namespace exot;

namespace {

double box_error(const FrameResult& r, const ReferenceTable& ref, size_t k) {
    return exot_test::box_distance(r.box, Box{ref.at(k, "x"), ref.at(k, "y"), ref.at(k, "w"), ref.at(k, "h")});
}

}  // namespace

TEST_CASE("replay: every frame agrees with the reference") {
    const ReferenceTable ref = exot_test::clip_a_reference_frames();
    REQUIRE(ref.rows.size() == 31);
    auto weights = ExotWeights::load(exot_test::seed1_weights());
    TrackingLoop tracker(weights);
    tracker.initialize(load_image(exot_test::clip_a_frame_path(0)), exot_test::clip_a_init_box());
    double worst_box = 0, worst_conf = 0, worst_score = 0, worst_pert = 0;
    for (size_t k = 0; k < ref.rows.size(); ++k) {
        const int frame = static_cast<int>(ref.at(k, "frame"));
        const Box state{ref.at(k, "crop_x"), ref.at(k, "crop_y"), ref.at(k, "crop_w"), ref.at(k, "crop_h")};
        const FrameResult r = tracker.track_from(load_image(exot_test::clip_a_frame_path(frame)), state,
                                                 ref.at(k, "template_updated") != 0);
        const double crop = weights->cfg.search_size / ref.at(k, "resize_factor");
        const double be = box_error(r, ref, k) / crop;
        const double ce = std::fabs(r.conf - ref.at(k, "conf_score"));
        const double se = std::fabs(r.f_max - ref.at(k, "f_max")) / std::max(1.0, std::fabs(ref.at(k, "f_max")));
        const double pe = std::fabs(r.score_perturbed - ref.at(k, "f_pert_max")) / std::max(1.0, std::fabs(ref.at(k, "f_pert_max")));
        worst_box = std::max(worst_box, be);
        worst_conf = std::max(worst_conf, ce);
        worst_score = std::max(worst_score, se);
        worst_pert = std::max(worst_pert, pe);
        INFO("frame " << frame);
        CHECK(r.resize_factor == doctest::Approx(ref.at(k, "resize_factor")).epsilon(1e-12));
        CHECK(be <= 2e-4);
        CHECK(ce <= 1e-4);
        CHECK(se <= 1e-4);
        CHECK(r.f_argmax == static_cast<int>(ref.at(k, "f_argmax")));
        if (tracker.exit_aware() && r.score_perturbed != r.score) {  // once the ODIN step runs
            CHECK(pe <= 1e-4);
            CHECK(r.f_pert_argmax == static_cast<int>(ref.at(k, "f_pert_argmax")));
        }
    }
    std::printf("replay worst: box %.3g of the crop, conf %.3g, score %.3g, perturbed score %.3g\n", worst_box,
                worst_conf, worst_score, worst_pert);
}

TEST_CASE("free-running: report how many frames agree") {
    const ReferenceTable ref = exot_test::clip_a_reference_frames();
    auto weights = ExotWeights::load(exot_test::seed1_weights());
    TrackingLoop tracker(weights);
    tracker.initialize(load_image(exot_test::clip_a_frame_path(0)), exot_test::clip_a_init_box());
    int agree = 0, updates_same = 0;
    for (size_t k = 0; k < ref.rows.size(); ++k) {
        const FrameResult r =
            tracker.track(load_image(exot_test::clip_a_frame_path(static_cast<int>(ref.at(k, "frame")))));
        const double crop = weights->cfg.search_size / ref.at(k, "resize_factor");
        agree += box_error(r, ref, k) / crop <= 2e-4;
        updates_same += r.template_updated == (ref.at(k, "template_updated") != 0);
    }
    std::printf("free-running: %d/31 frames within 2e-4 of the crop, template updates identical on %d/31\n", agree,
                updates_same);
    CHECK(agree >= 1);  // the first frame crops around the same initial box
}
