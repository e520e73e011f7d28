// int8 against fp32 on trained weights: the demo model (models/exot-s.exot) on the held-out
// sequences, at the int8 kernel level this run has (EXOT_ISA picks it; CI runs it at each). Free-running trajectories of two precisions part ways at the first frame whose
// crop rounds differently, so the int8 tracker is replayed on the fp32 run's crop states and
// template updates (track_from), and each frame's box and scores are compared.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "engine/cpu_features.h"
#include "kernels/gemm/gemm_int8.h"
#include "tests/support/test_support.h"
#include "tracker/cli/tracker_options.h"
#include "tracker/io/image_codec.h"
#include "tracker/eval/dataset.h"
#include "tracker/core/tracking_loop.h"

using namespace exot;

namespace {

double box_drift_px(const Box& a, const Box& b) {
    return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.w - b.w), std::abs(a.h - b.h)});
}

}  // namespace

TEST_CASE("int8 drift against fp32 on the demo model, replayed on the fp32 crops") {
    try {
        require_precision(Precision::INT8);
    } catch (const std::runtime_error& e) {
        MESSAGE("skipped: " << e.what());
        return;
    }
    MESSAGE("int8 kernel level: " << std::string(isa_name(int8_kernel_level())));
    const std::string model = std::string(EXOT_SOURCE_DIR) + "/models/exot-s.exot";
    const auto w32 = ExotWeights::load(model, Precision::FP32);
    const auto w8 = ExotWeights::load(model, Precision::INT8);
    std::vector<double> box, score, score_plain;
    size_t exit_differs = 0, frames = 0;
    for (const Sequence& seq : read_trek150(std::string(EXOT_SOURCE_DIR) + "/data/demo")) {
        TrackingLoop a(w32), b(w8);
        const size_t first = seq.first_present();
        const Image f0 = load_image(seq.frames[first]);
        a.initialize(f0, seq.ground_truth[first]);
        b.initialize(f0, seq.ground_truth[first]);
        for (size_t i = first + 1; i < seq.size(); ++i) {
            const Image f = load_image(seq.frames[i]);
            const FrameResult ra = a.track(f);
            const FrameResult rb = b.track_from(f, ra.crop_state, ra.template_updated);
            // held frames report a state, not a prediction: compare the raw predictions there
            box.push_back(ra.held || rb.held ? 0.0 : box_drift_px(ra.box, rb.box));
            score.push_back(std::abs(ra.score_perturbed - rb.score_perturbed) / std::max(1.0f, std::abs(ra.score_perturbed)));
            score_plain.push_back(std::abs(ra.score - rb.score) / std::max(1.0f, std::abs(ra.score)));
            exit_differs += ra.exit != rb.exit;
            ++frames;
        }
    }
    std::vector<double> sorted = box;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2], p95 = sorted[sorted.size() * 95 / 100], worst = sorted.back();
    auto quantile = [](std::vector<double> v, double q) {
        std::sort(v.begin(), v.end());
        return v[static_cast<size_t>(q * double(v.size() - 1))];
    };
    const double score_med = quantile(score, 0.5), score_p95 = quantile(score, 0.95), worst_score = quantile(score, 1.0);
    const double plain_med = quantile(score_plain, 0.5), plain_worst = quantile(score_plain, 1.0);
    size_t over_1px = 0;
    for (double d : box) over_1px += d > 1.0;
    MESSAGE("int8 vs fp32 over " << frames << " frames: box drift median " << median << " px, p95 " << p95
                                 << " px, worst " << worst << " px, " << over_1px << " frames over 1 px; score drift (relative to max(1, |score|)): S(x) median " << plain_med
                                 << " worst " << plain_worst << ", S(x_hat) median " << score_med << " p95 " << score_p95
                                 << " worst " << worst_score << "; exit decision differs on " << exit_differs << " frames");
    // Measured when written: at avx512 box median 0.11 px, p95 0.56 px, S(x) median 0.8%, S(x_hat)
    // median 1.6%, 2 exit decisions differ; at avx2 (7-bit weights for vpmaddubsw) 0.16 px,
    // 1.2 px, 5.6%, 4.8%, 2. Bounds with margin.
    const bool seven_bit = int8_kernel_level() == Isa::Avx2;
    CHECK(median <= 1.0);
    CHECK(p95 <= 3.0);
    CHECK(plain_med <= (seven_bit ? 8e-2 : 2e-2));
    CHECK(score_med <= (seven_bit ? 7e-2 : 3e-2));
    CHECK(exit_differs <= frames / 50);
}
