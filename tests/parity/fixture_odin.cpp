// The ODIN step equals the upstream PyTorch EXOT's on frame 1 of clip_a, fed the reference's own
// batch_feat: the gradient d(-max f)/d batch_feat, the sign tensor, the perturbed feature, the
// head's outputs on it, and the epsilon sweep; then the same through the tracker end to end.
#include "tests/parity/fixture_main.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "tests/support/clip_a.h"
#include "tests/support/kernel_checks.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/io/image_codec.h"
#include "tracker/model/ood_gradient.h"
#include "tracker/io/reference_table.h"
#include "tracker/io/tensor_dump.h"

using namespace exot;

namespace {

const std::string& ref_dir() {
    static const std::string d = exot_test::fixtures_dir() + "/clip_a/reference/";
    return d;
}

std::vector<float> ref(const std::string& name) { return exot_test::read_f32(ref_dir() + "tensors/" + name + ".bin"); }

// [C, P] <-> [P, C]
std::vector<float> transpose(const std::vector<float>& a, int64_t rows, int64_t cols) {
    std::vector<float> t(a.size());
    for (int64_t i = 0; i < rows; ++i)
        for (int64_t j = 0; j < cols; ++j) t[size_t(j * rows + i)] = a[size_t(i * cols + j)];
    return t;
}

void check_close(const char* what, const float* ours, const std::vector<float>& r, double tol = 1e-4) {
    const double err = exot_test::max_abs_diff(ours, r.data(), r.size());
    const double scale = exot_test::max_abs(r.data(), r.size());
    std::printf("  %-26s max|diff| %.3g  max|ref| %.3g  rel %.3g\n", what, err, scale, err / scale);
    CHECK_MESSAGE(err <= tol * scale, what << ": max |diff| " << err << " > " << tol << " x " << scale);
}

struct SignReport {
    int mismatches = 0;
    double max_grad_at_mismatch = 0;   // max |reference grad| where the signs differ
};

// Mismatching signs are allowed only where the reference gradient is below `tiny`; x_hat must
// agree (to float rounding) everywhere the signs agree.
SignReport check_sign_and_x_hat(const std::vector<float>& sign, const std::vector<float>& x_hat,
                                const std::vector<float>& ref_sign, const std::vector<float>& ref_x_hat,
                                const std::vector<float>& ref_grad, double tiny, int max_mismatches,
                                double x_tol) {
    SignReport s;
    double x_err = 0;
    for (size_t i = 0; i < sign.size(); ++i) {
        if (sign[i] != ref_sign[i]) {
            ++s.mismatches;
            s.max_grad_at_mismatch = std::max(s.max_grad_at_mismatch, double(std::fabs(ref_grad[i])));
        } else {
            x_err = std::max(x_err, double(std::fabs(x_hat[i] - ref_x_hat[i])));
        }
    }
    std::printf("  sign mismatches %d of %zu, max |ref grad| there %.3g (tolerated below %.3g); "
                "x_hat max|diff| where the signs agree %.3g\n",
                s.mismatches, sign.size(), s.max_grad_at_mismatch, tiny, x_err);
    CHECK(s.max_grad_at_mismatch <= tiny);
    CHECK(s.mismatches <= max_mismatches);
    CHECK(x_err <= x_tol * exot_test::max_abs(ref_x_hat.data(), ref_x_hat.size()));
    return s;
}

struct IsaGuard {
    ~IsaGuard() {
        set_isa_limit(best_supported_isa());
        set_num_threads(1);
    }
};

}  // namespace

TEST_CASE("ODIN step on the reference's batch_feat") {
    IsaGuard guard;
    auto w = ExotWeights::load(exot_test::seed1_weights());
    const ExotConfig& c = w->cfg;
    const OodHeadWeights& ow = w->ood;
    const int P = ow.in_size * ow.in_size, C = ow.in_channels;
    REQUIRE(c.odin_version == OdinVersion::Ori);
    OodHead head(ow);
    OodHead perturbed(ow);
    OodGradient backward(ow);

    const std::vector<float> x = transpose(ref("odin_batch_feat"), C, P);   // -> [P, C]
    const std::vector<float> ref_grad = ref("odin_grad_batch_feat"), ref_sign = ref("odin_grad_sign_std"),
                             ref_x_hat = ref("odin_batch_feat_perturbed");
    const double grad_scale = exot_test::max_abs(ref_grad.data(), ref_grad.size());
    const float eps = static_cast<float>(c.odin_epsilon);
    REQUIRE(eps == 0.0025f);

    std::vector<float> grad(x.size()), sign(x.size()), x_hat(x.size());
    std::vector<Isa> isas{Isa::Scalar};
    if (int(best_supported_isa()) >= int(Isa::Avx2)) isas.push_back(Isa::Avx2);
    if (best_supported_isa() == Isa::Avx512) isas.push_back(Isa::Avx512);
    for (Isa isa : isas) {
        set_isa_limit(isa);
        set_num_threads(2);
        std::printf("ISA %s (weights packed for %s)\n", isa_name(isa), isa_name(best_supported_isa()));
        CAPTURE(isa_name(isa));
        head.forward(x.data());
        check_close("odin_h", head.h(), ref("odin_h"));
        check_close("odin_f", head.f(), ref("odin_f"));
        const float g = head.g();
        check_close("odin_g", &g, ref("odin_g"));

        std::fill(grad.begin(), grad.end(), NAN);
        backward.input_gradient(head, OdinVersion::Ori, grad.data());
        const std::vector<float> grad_cm = transpose(grad, P, C);
        check_close("odin_grad_batch_feat", grad_cm.data(), ref_grad);

        odin_perturb(x.data(), grad.data(), P, C, c.norm_std.data(), eps, x_hat.data(), sign.data());
        check_sign_and_x_hat(transpose(sign, P, C), transpose(x_hat, P, C), ref_sign, ref_x_hat, ref_grad,
                             1e-4 * grad_scale, 8, 1e-7);

        perturbed.forward(x_hat.data());
        check_close("odin_h_perturbed", perturbed.h(), ref("odin_h_perturbed"));
        check_close("odin_f_perturbed", perturbed.f(), ref("odin_f_perturbed"));
        const float gp = perturbed.g();
        check_close("odin_g_perturbed", &gp, ref("odin_g_perturbed"));
    }
    set_isa_limit(best_supported_isa());

    // The epsilon sweep of frame 1: max f', argmax f', max h', g' for each epsilon.
    head.forward(x.data());
    backward.input_gradient(head, OdinVersion::Ori, grad.data());
    const ReferenceTable sweep = read_reference_table(ref_dir() + "eps_sweep.tsv");
    REQUIRE(sweep.rows.size() == 7);
    double worst = 0;
    for (size_t i = 0; i < sweep.rows.size(); ++i) {
        const float e = static_cast<float>(sweep.at(i, "epsilon"));
        odin_perturb(x.data(), grad.data(), P, C, c.norm_std.data(), e, x_hat.data(), nullptr);
        perturbed.forward(x_hat.data());
        int am = -1;
        const double got[4] = {odin_score(perturbed, OdinVersion::Ori, &am), odin_score(perturbed, OdinVersion::H, nullptr),
                               perturbed.g(), -odin_score(perturbed, OdinVersion::Ori, nullptr)};
        const char* cols[4] = {"f_pert_max", "h_pert_max", "g_pert", "meanscore"};
        CAPTURE(e);
        CHECK(am == int(sweep.at(i, "f_pert_argmax")));
        for (int k = 0; k < 4; ++k) {
            const double r = sweep.at(i, cols[k]);
            const double rel = std::fabs(got[k] - r) / std::max(1.0, std::fabs(r));
            worst = std::max(worst, rel);
            CHECK_MESSAGE(rel <= 1e-4, cols[k] << " " << got[k] << " vs " << r);
        }
    }
    std::printf("  eps sweep (%zu epsilons): worst |diff| / max(1, |ref|) %.3g\n", sweep.rows.size(), worst);

}

TEST_CASE("the tracker's ODIN step on frame 1 matches the reference") {
    const ReferenceTable frames = exot_test::clip_a_reference_frames();
    TrackerOptions opt;
    opt.keep_intermediates = true;
    TrackingLoop tracker(ExotWeights::load(exot_test::seed1_weights()), opt);
    CHECK(tracker.odin_step().grad == nullptr);
    const Box init = exot_test::clip_a_init_box();
    tracker.initialize(load_image(exot_test::clip_a_frame_path(0)), init);
    const Box state{frames.at(0, "crop_x"), frames.at(0, "crop_y"), frames.at(0, "crop_w"), frames.at(0, "crop_h")};
    const FrameResult r = tracker.track_from(load_image(exot_test::clip_a_frame_path(1)), state, false);

    // The end-to-end input differs from the reference's by the forward's rounding (~1e-6 relative),
    // so the frame's scores are held to 1e-4 relative.
    auto near = [](double got, double want) { return std::fabs(got - want) <= 1e-4 * std::max(1.0, std::fabs(want)); };
    std::printf("  frame 1: f_max %.7g (ref %.7g), f_pert_max %.7g (ref %.7g), argmax %d/%d (ref %g/%g)\n", r.f_max,
                frames.at(0, "f_max"), r.score_perturbed, frames.at(0, "f_pert_max"), r.f_argmax, r.f_pert_argmax,
                frames.at(0, "f_argmax"), frames.at(0, "f_pert_argmax"));
    CHECK(near(r.f_max, frames.at(0, "f_max")));
    CHECK(near(r.h_max, frames.at(0, "h_max")));
    CHECK(near(r.g, frames.at(0, "g")));
    CHECK(near(r.score_perturbed, frames.at(0, "f_pert_max")));
    CHECK(near(-r.score_perturbed, frames.at(0, "meanscore")));
    CHECK(r.f_argmax == int(frames.at(0, "f_argmax")));
    CHECK(r.f_pert_argmax == int(frames.at(0, "f_pert_argmax")));
    CHECK(r.score_perturbed > r.score);

    const OdinStepView view = tracker.odin_step();
    REQUIRE(view.grad != nullptr);
    std::vector<DumpTensor> dump = collect_dump(tracker.network(), &view);
    auto find = [&](const std::string& n) -> const DumpTensor& {
        for (const DumpTensor& t : dump)
            if (t.name == n) return t;
        FAIL("dump lacks " << n);
        return dump.front();
    };
    const std::vector<float> ref_grad = ref("odin_grad_batch_feat");
    check_close("odin_grad_batch_feat", find("odin_grad_batch_feat").data.data(), ref_grad);
    CHECK(find("odin_grad_batch_feat").shape == std::vector<int64_t>{1, 256, 400});
    check_sign_and_x_hat(find("odin_grad_sign_std").data, find("odin_batch_feat_perturbed").data,
                         ref("odin_grad_sign_std"), ref("odin_batch_feat_perturbed"), ref_grad,
                         1e-3 * exot_test::max_abs(ref_grad.data(), ref_grad.size()), 40, 1e-5);
    for (const char* n : {"odin_h_perturbed", "odin_g_perturbed", "odin_f_perturbed", "odin_h", "odin_f"})
        check_close(n, find(n).data.data(), ref(n));
    // The network's own head still holds the unperturbed activations.
    check_close("odin_reduce (unperturbed)", find("odin_reduce").data.data(), ref("odin_reduce"));
}
