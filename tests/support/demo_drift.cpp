#include "tests/support/demo_drift.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "tracker/core/tracking_loop.h"
#include "tracker/eval/box_metrics.h"
#include "tracker/eval/dataset.h"
#include "tracker/eval/exit_metrics.h"
#include "tracker/io/image_codec.h"

namespace exot_test {

namespace {

double box_drift_px(const exot::Box& a, const exot::Box& b) {
    return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.w - b.w), std::abs(a.h - b.h)});
}

double quantile(std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v[static_cast<size_t>(q * double(v.size() - 1))];
}

}  // namespace

DemoDrift demo_drift_against_fp32(exot::Precision test) {
    using namespace exot;
    const std::string model = std::string(EXOT_SOURCE_DIR) + "/models/exot-s.exot";
    const auto w32 = ExotWeights::load(model, Precision::FP32);
    const auto wt = ExotWeights::load(model, test);
    std::vector<double> box, perturbed, plain;
    DemoDrift d;
    size_t sequences = 0, scored = 0;
    for (const Sequence& seq : read_trek150(std::string(EXOT_SOURCE_DIR) + "/data/demo")) {
        TrackingLoop a(w32), b(wt);
        const size_t first = seq.first_present();
        const Image f0 = load_image(seq.frames[first]);
        a.initialize(f0, seq.ground_truth[first]);
        b.initialize(f0, seq.ground_truth[first]);
        std::vector<Box> boxes_a{seq.ground_truth[first]}, boxes_b{seq.ground_truth[first]},
            truth{seq.ground_truth[first]};
        std::vector<double> present_a, absent_a, present_b, absent_b;
        for (size_t i = first + 1; i < seq.size(); ++i) {
            const Image f = load_image(seq.frames[i]);
            const FrameResult ra = a.track(f);
            const FrameResult rb = b.track_from(f, ra.crop_state, ra.template_updated);
            boxes_a.push_back(ra.box);
            boxes_b.push_back(rb.box);
            truth.push_back(seq.ground_truth[i]);
            (seq.present(i) ? present_a : absent_a).push_back(ra.score_perturbed);
            (seq.present(i) ? present_b : absent_b).push_back(rb.score_perturbed);
            // held frames report a state, not a prediction: nothing to compare there
            box.push_back(ra.held || rb.held ? 0.0 : box_drift_px(ra.box, rb.box));
            perturbed.push_back(std::abs(ra.score_perturbed - rb.score_perturbed) /
                                std::max(1.0f, std::abs(ra.score_perturbed)));
            plain.push_back(std::abs(ra.score - rb.score) / std::max(1.0f, std::abs(ra.score)));
            d.exit_differs += ra.exit != rb.exit;
            ++d.frames;
        }
        ++sequences;
        d.auc_fp32 += sequence_box_metrics(boxes_a, truth).auc;
        d.auc_test += sequence_box_metrics(boxes_b, truth).auc;
        if (!present_a.empty() && !absent_a.empty()) {
            ++scored;
            d.auroc_fp32 += auroc(present_a, absent_a);
            d.auroc_test += auroc(present_b, absent_b);
        }
    }
    REQUIRE(d.frames > 0);
    REQUIRE(scored > 0);
    d.auc_fp32 /= double(sequences);
    d.auc_test /= double(sequences);
    d.auroc_fp32 /= double(scored);
    d.auroc_test /= double(scored);
    std::vector<double> sorted = box;
    std::sort(sorted.begin(), sorted.end());
    d.box_median = sorted[sorted.size() / 2];
    d.box_p95 = sorted[sorted.size() * 95 / 100];
    d.box_worst = sorted.back();
    for (double px : box) d.box_over_1px += px > 1.0;
    d.plain_median = quantile(plain, 0.5);
    d.plain_worst = quantile(plain, 1.0);
    d.perturbed_median = quantile(perturbed, 0.5);
    d.perturbed_p95 = quantile(perturbed, 0.95);
    d.perturbed_worst = quantile(perturbed, 1.0);
    MESSAGE(std::string(precision_name(test)) << " vs fp32 over " << d.frames << " frames: box drift median " << d.box_median
                                 << " px, p95 " << d.box_p95 << " px, worst " << d.box_worst << " px, " << d.box_over_1px
                                 << " frames over 1 px; score drift (relative to max(1, |score|)): S(x) median "
                                 << d.plain_median << " worst " << d.plain_worst << ", S(x_hat) median "
                                 << d.perturbed_median << " p95 " << d.perturbed_p95 << " worst " << d.perturbed_worst
                                 << "; exit decision differs on " << d.exit_differs << " frames; on these crops box AUC "
                                 << 100 * d.auc_test << "% (fp32 " << 100 * d.auc_fp32 << "%), exit AUROC "
                                 << 100 * d.auroc_test << "% (fp32 " << 100 * d.auroc_fp32 << "%)");
    return d;
}

}  // namespace exot_test
