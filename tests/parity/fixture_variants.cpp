// Every OOD-head variant of the fixtures' variants/variants.tsv that has reference data (the
// paper's Table II rows and the cos / euc / cls heads), against the upstream run on clip A:
// - the head alone on the reference's own head input (frame 1): its tensors, the gradient, the
//   sign tensor, x_hat, the perturbed outputs and the epsilon sweep;
// - the gradient against a central finite difference of the score along the ODIN direction;
// - the tracker replayed on every frame: boxes and confidence as the default model's (the OOD
//   head never feeds back), score and perturbed score within 1e-4 relative, and frame 1's head
//   input as the engine computes it (encoder tokens, the L1-normalised similarity features, hs).
#include "tests/parity/fixture_main.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "engine/cpu_features.h"
#include "tests/support/clip_a.h"
#include "tests/support/kernel_checks.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/io/image_codec.h"
#include "tracker/io/reference_table.h"
#include "tracker/io/tensor_dump.h"
#include "tracker/model/ood_gradient.h"

using namespace exot;

namespace {

struct Variant {
    std::string name, head_abs, odin_type, head_class, data;
    std::string dir() const { return exot_test::fixtures_dir() + "/" + data + "/"; }
    std::string weights() const { return exot_test::testdata_dir() + "/variants/" + name + ".exot"; }
    bool cls() const { return odin_type == "cls"; }
};

// The rows of variants.tsv with reference data (column data != "-").
std::vector<Variant> variants() {
    const std::string path = exot_test::fixtures_dir() + "/variants/variants.tsv";
    std::ifstream f(path);
    REQUIRE_MESSAGE(f, path << " missing");
    std::vector<Variant> out;
    std::string line;
    std::getline(f, line);   // header
    while (std::getline(f, line)) {
        std::istringstream s(line);
        Variant v;
        std::string kind, manifest;
        std::getline(s, v.name, '\t');
        std::getline(s, v.head_abs, '\t');
        std::getline(s, v.odin_type, '\t');
        std::getline(s, v.head_class, '\t');
        std::getline(s, kind, '\t');
        std::getline(s, manifest, '\t');
        std::getline(s, v.data, '\t');
        if (!v.name.empty() && v.data != "-") out.push_back(v);
    }
    REQUIRE(out.size() >= 8);
    return out;
}

std::vector<float> ref(const Variant& v, const std::string& name) {
    return exot_test::read_f32(v.dir() + "tensors/" + name + ".bin");
}

bool has_ref(const Variant& v, const std::string& name) {
    return exot_test::file_exists(v.dir() + "tensors/" + name + ".bin");
}

// [C, P] <-> [P, C]; the identity for hs (P = 1).
std::vector<float> transpose(const std::vector<float>& a, int64_t rows, int64_t cols) {
    std::vector<float> t(a.size());
    for (int64_t i = 0; i < rows; ++i)
        for (int64_t j = 0; j < cols; ++j) t[size_t(j * rows + i)] = a[size_t(i * cols + j)];
    return t;
}

double check_close(const char* what, const float* ours, const std::vector<float>& r, double tol = 1e-4) {
    const double err = exot_test::max_abs_diff(ours, r.data(), r.size());
    const double scale = exot_test::max_abs(r.data(), r.size());
    std::printf("    %-28s max|diff| %.3g  max|ref| %.3g  rel %.3g\n", what, err, scale, err / scale);
    CHECK_MESSAGE(err <= tol * scale, what << ": max |diff| " << err << " > " << tol << " x " << scale);
    return err / scale;
}

// Sign mismatches only where the reference gradient is below `tiny`; x_hat agrees elsewhere.
void check_sign_and_x_hat(const std::vector<float>& sign, const std::vector<float>& x_hat, const Variant& v,
                          double tiny_rel, int max_mismatches, double x_tol) {
    const std::vector<float> rs = ref(v, "odin_grad_sign_std"), rx = ref(v, "odin_batch_feat_perturbed"),
                             rg = ref(v, "odin_grad_batch_feat");
    const double tiny = tiny_rel * exot_test::max_abs(rg.data(), rg.size());
    int mismatches = 0;
    double at_mismatch = 0, x_err = 0;
    for (size_t i = 0; i < sign.size(); ++i) {
        if (sign[i] != rs[i]) {
            ++mismatches;
            at_mismatch = std::max(at_mismatch, double(std::fabs(rg[i])));
        } else {
            x_err = std::max(x_err, double(std::fabs(x_hat[i] - rx[i])));
        }
    }
    std::printf("    sign mismatches %d of %zu (max |ref grad| there %.3g, tolerated below %.3g); x_hat max|diff| %.3g\n",
                mismatches, sign.size(), at_mismatch, tiny, x_err);
    CHECK(at_mismatch <= tiny);
    CHECK(mismatches <= max_mismatches);
    CHECK(x_err <= x_tol * exot_test::max_abs(rx.data(), rx.size()));
}

// The head's outputs against the reference names of its kind (cls: logits, else h, g, f).
void check_outputs(const Variant& v, const OodHead& head, bool perturbed) {
    const std::string sfx = perturbed ? "_perturbed" : "";
    if (v.cls()) {
        check_close(("cls_logits" + sfx).c_str(), head.f(), ref(v, "cls_logits" + sfx));
        return;
    }
    check_close(("odin_h" + sfx).c_str(), head.h(), ref(v, "odin_h" + sfx));
    check_close(("odin_f" + sfx).c_str(), head.f(), ref(v, "odin_f" + sfx));
    const float g = head.g();
    check_close(("odin_g" + sfx).c_str(), &g, ref(v, "odin_g" + sfx));
}

// The score ODIN maximises: max f (cls: max logit), as upstream's loss -max f.
double score(const OodHead& head) { return odin_score(head, OdinVersion::Ori, nullptr); }

}  // namespace

TEST_CASE("variants: the head, its gradient and the ODIN step on the reference's head input") {
    for (const Variant& v : variants()) {
        CAPTURE(v.name);
        std::printf("%s (%s / %s, %s)\n", v.name.c_str(), v.head_abs.c_str(), v.odin_type.c_str(), v.head_class.c_str());
        auto w = ExotWeights::load(v.weights());
        const ExotConfig& c = w->cfg;
        CHECK(ood_head_input_name(c.ood_input) == v.head_abs);
        CHECK(ood_head_type_name(c.ood_type) == v.odin_type);
        const OodHeadWeights& ow = w->ood;
        const int P = ow.input_pixels(), C = ow.in_channels;
        OodHead head(ow), perturbed(ow);
        OodGradient backward(ow);
        const std::vector<float> x = transpose(ref(v, "odin_batch_feat"), C, P);
        REQUIRE(int64_t(x.size()) == ow.input_count());
        head.forward(x.data());
        for (const auto& [name, p] : {std::pair<const char*, const float*>{"odin_reduce", nullptr},
                                      {"odin_pooled", head.pooled()}, {"odin_fc0", head.fc1_out()},
                                      {"odin_fc1", head.fc2_out()}, {"odin_feat", head.feat()},
                                      {"odin_feat_norm", head.feat_norm()},
                                      {"odin_w_norm", ow.h_weight_norm.empty() ? nullptr : ow.h_weight_norm.data()}}) {
            if (!has_ref(v, name) || !p) continue;
            check_close(name, p, ref(v, name));
        }
        if (has_ref(v, "odin_reduce")) {
            const int r = ow.in_size / 2;
            check_close("odin_reduce", transpose(std::vector<float>(head.reduce_out(), head.reduce_out() + size_t(r) * r * ow.reduce),
                                                 int64_t(r) * r, ow.reduce).data(), ref(v, "odin_reduce"));
        }
        check_outputs(v, head, false);

        std::vector<float> grad(x.size(), NAN), sign(x.size()), x_hat(x.size());
        backward.input_gradient(head, OdinVersion::Ori, grad.data());
        const double grad_rel = check_close("odin_grad_batch_feat", transpose(grad, P, C).data(), ref(v, "odin_grad_batch_feat"));
        const float eps = static_cast<float>(c.odin_epsilon);
        odin_perturb(x.data(), grad.data(), P, C, c.norm_std.data(), eps, x_hat.data(), sign.data());
        check_sign_and_x_hat(transpose(sign, P, C), transpose(x_hat, P, C), v, 1e-4, 8, 1e-7);
        perturbed.forward(x_hat.data());
        check_outputs(v, perturbed, true);

        // Finite differences of S along the sign direction d: (S(x + dd) - S(x - dd)) / 2d = grad(-S) . (-d).
        double fd_rel = 0;
        {
            std::vector<float> dir(x.size()), xp(x.size()), xm(x.size());
            double analytic = 0;
            for (size_t i = 0; i < x.size(); ++i) {
                dir[i] = grad[i] >= 0 ? -1.f : 1.f;   // the ascent direction of S
                analytic += -double(grad[i]) * dir[i];
            }
            // A step that moves S by about 0.1%: large against float32 rounding of S, small against
            // the curvature (ReLU kinks) of the head.
            const double step = 1e-3 * std::fabs(score(head)) / std::fabs(analytic);
            for (size_t i = 0; i < x.size(); ++i) {
                xp[i] = x[i] + float(step) * dir[i];
                xm[i] = x[i] - float(step) * dir[i];
            }
            perturbed.forward(xp.data());
            const double sp = score(perturbed);
            perturbed.forward(xm.data());
            const double sm = score(perturbed);
            const double fd = (sp - sm) / (2 * step);
            fd_rel = std::fabs(fd - analytic) / std::fabs(analytic);
            std::printf("    finite difference along sign(grad): %.6g, analytic %.6g, rel %.3g\n", fd, analytic, fd_rel);
            CHECK(fd_rel <= 2e-3);
        }

        // The epsilon sweep of frame 1.
        const ReferenceTable sweep = read_reference_table(v.dir() + "eps_sweep.tsv");
        REQUIRE(sweep.rows.size() == 7);
        double worst = 0;
        for (size_t i = 0; i < sweep.rows.size(); ++i) {
            const float e = static_cast<float>(sweep.at(i, "epsilon"));
            odin_perturb(x.data(), grad.data(), P, C, c.norm_std.data(), e, x_hat.data(), nullptr);
            perturbed.forward(x_hat.data());
            int am = -1;
            const double f_max = odin_score(perturbed, OdinVersion::Ori, &am);
            CAPTURE(e);
            CHECK(am == int(sweep.at(i, "f_pert_argmax")));
            std::vector<std::pair<const char*, double>> got{{"f_pert_max", f_max}, {"meanscore", -f_max}};
            if (!v.cls()) {
                got.push_back({"h_pert_max", odin_score(perturbed, OdinVersion::H, nullptr)});
                got.push_back({"g_pert", perturbed.g()});
            }
            for (const auto& col_val : got) {  // no structured binding: CHECK_MESSAGE captures it
                const auto& col = col_val.first;
                const double val = col_val.second;
                const double r = sweep.at(i, col);
                const double rel = std::fabs(val - r) / std::fabs(r);
                worst = std::max(worst, rel);
                CHECK_MESSAGE(rel <= 1e-4, col << " " << val << " vs " << r);
            }
        }
        std::printf("  %s head: gradient rel %.3g, finite difference rel %.3g, eps sweep (7) worst rel %.3g\n",
                    v.name.c_str(), grad_rel, fd_rel, worst);
    }
}

TEST_CASE("variants: replay of clip A on every frame") {
    const ReferenceTable base = exot_test::clip_a_reference_frames();
    std::vector<Image> frames;
    for (int i = 0; i <= int(base.rows.size()); ++i) frames.push_back(load_image(exot_test::clip_a_frame_path(i)));
    for (const Variant& v : variants()) {
        CAPTURE(v.name);
        const ReferenceTable ref_frames = read_reference_table(v.dir() + "frames.tsv");
        REQUIRE(ref_frames.rows.size() == base.rows.size());
        auto w = ExotWeights::load(v.weights());
        TrackerOptions opt;
        opt.keep_intermediates = true;
        TrackingLoop tracker(w, opt);
        tracker.initialize(frames[0], exot_test::clip_a_init_box());
        double worst_score = 0, worst_pert = 0, worst_box = 0, worst_conf = 0;
        // hs is the decoder's output: it reaches the head end to end with ~1e-5 relative rounding
        // (after 12 transformer layers), which the MLP-only head amplifies up to ~20x on some frames
        // (f = h / g with g ~ 0.25); on the reference's own hs the head agrees to ~1e-6 (test above).
        const double tol = v.head_abs == "hs" ? 5e-4 : 1e-4;
        for (size_t k = 0; k < ref_frames.rows.size(); ++k) {
            const int frame = int(ref_frames.at(k, "frame"));
            CAPTURE(frame);
            const Box state{ref_frames.at(k, "crop_x"), ref_frames.at(k, "crop_y"), ref_frames.at(k, "crop_w"),
                            ref_frames.at(k, "crop_h")};
            const FrameResult r = tracker.track_from(frames[size_t(frame)], state, ref_frames.at(k, "template_updated") != 0);
            // Tracking columns are the default model's, bit for bit, in the variant's table too.
            CHECK(ref_frames.at(k, "x") == base.at(k, "x"));
            CHECK(ref_frames.at(k, "conf_score") == base.at(k, "conf_score"));
            const double crop = w->cfg.search_size / ref_frames.at(k, "resize_factor");
            const double be = exot_test::box_distance(r.box, Box{ref_frames.at(k, "x"), ref_frames.at(k, "y"),
                                                                 ref_frames.at(k, "w"), ref_frames.at(k, "h")}) / crop;
            const double ce = std::fabs(r.conf - ref_frames.at(k, "conf_score"));
            const double se = std::fabs(r.f_max - ref_frames.at(k, "f_max")) / std::fabs(ref_frames.at(k, "f_max"));
            const double pe = std::fabs(r.score_perturbed - ref_frames.at(k, "f_pert_max")) /
                              std::fabs(ref_frames.at(k, "f_pert_max"));
            worst_box = std::max(worst_box, be);
            worst_conf = std::max(worst_conf, ce);
            worst_score = std::max(worst_score, se);
            worst_pert = std::max(worst_pert, pe);
            CHECK(be <= 2e-4);
            CHECK(ce <= 1e-4);
            CHECK(se <= tol);
            CHECK(pe <= tol);
            CHECK(std::fabs(-r.score_perturbed - ref_frames.at(k, "meanscore")) <= tol * std::fabs(ref_frames.at(k, "meanscore")));
            CHECK(r.f_argmax == int(ref_frames.at(k, "f_argmax")));
            CHECK(r.f_pert_argmax == int(ref_frames.at(k, "f_pert_argmax")));
            if (ref_frames.has("g")) {
                CHECK(std::fabs(r.g - ref_frames.at(k, "g")) <= tol * std::fabs(ref_frames.at(k, "g")));
                CHECK(std::fabs(r.h_max - ref_frames.at(k, "h_max")) <= tol * std::fabs(ref_frames.at(k, "h_max")));
            } else {
                CHECK(std::isnan(r.g));   // cls: no g, and none is shown
            }
            if (frame != 1) continue;
            // Frame 1: the head input and the ODIN tensors as the engine computes them end to end.
            const OdinStepView view = tracker.odin_step();
            REQUIRE(view.grad != nullptr);
            const std::vector<DumpTensor> dump = collect_dump(tracker.network(), &view);
            for (const DumpTensor& t : dump) {
                const bool head_tensor = t.name.rfind("odin_", 0) == 0 || t.name.rfind("sim_", 0) == 0 ||
                                         t.name.rfind("cls_logits", 0) == 0;
                if (!head_tensor || !has_ref(v, t.name) || t.name == "odin_grad_sign_std" ||
                    t.name == "odin_batch_feat_perturbed")
                    continue;
                const std::vector<float> r_t = ref(v, t.name);
                REQUIRE(r_t.size() == t.data.size());
                check_close(t.name.c_str(), t.data.data(), r_t, t.name == "odin_grad_batch_feat" ? 1e-3 : 1e-4);
            }
            auto find = [&](const char* n) {
                for (const DumpTensor& t : dump)
                    if (t.name == n) return t.data;
                FAIL("dump lacks " << n);
                return std::vector<float>();
            };
            // x_hat inherits the end-to-end input's rounding (up to ~4e-5 of its scale for sim_feat).
            check_sign_and_x_hat(find("odin_grad_sign_std"), find("odin_batch_feat_perturbed"), v, 1e-3, 40, 1e-4);
        }
        std::printf("  %s replay (%zu frames): box %.3g of the crop, conf %.3g, score rel %.3g, perturbed score rel %.3g\n",
                    v.name.c_str(), ref_frames.rows.size(), worst_box, worst_conf, worst_score, worst_pert);
    }
}

TEST_CASE("variants: the bf16 path runs every head (score, gradient direction, perturbed score)") {
    if (!bf16_available()) {
        MESSAGE("skipped: this CPU (or the active ISA) has no AVX512_BF16");
        return;
    }
    for (const Variant& v : variants()) {
        CAPTURE(v.name);
        // bf16 packs the convolutions and linear layers; cos / euc read h's weight in fp32.
        auto w = ExotWeights::load(v.weights(), Precision::BF16);
        const OodHeadWeights& ow = w->ood;
        const int P = ow.input_pixels(), C = ow.in_channels;
        OodHead head(ow), perturbed(ow);
        OodGradient backward(ow);
        const std::vector<float> x = transpose(ref(v, "odin_batch_feat"), C, P);
        head.forward(x.data());
        std::vector<float> grad(x.size()), x_hat(x.size());
        backward.input_gradient(head, OdinVersion::Ori, grad.data());
        odin_perturb(x.data(), grad.data(), P, C, w->cfg.norm_std.data(), float(w->cfg.odin_epsilon), x_hat.data(), nullptr);
        perturbed.forward(x_hat.data());
        const std::vector<float> rg = transpose(ref(v, "odin_grad_batch_feat"), C, P);
        double dot = 0, n1 = 0, n2 = 0;
        for (size_t i = 0; i < grad.size(); ++i) {
            dot += double(grad[i]) * rg[i];
            n1 += double(grad[i]) * grad[i];
            n2 += double(rg[i]) * rg[i];
        }
        const double cosine = dot / std::sqrt(n1 * n2);
        const std::vector<float> rf = ref(v, v.cls() ? "cls_logits" : "odin_f"),
                                 rfp = ref(v, v.cls() ? "cls_logits_perturbed" : "odin_f_perturbed");
        const double f_ref = *std::max_element(rf.begin(), rf.end()), fp_ref = *std::max_element(rfp.begin(), rfp.end());
        const double se = std::fabs(score(head) - f_ref) / std::fabs(f_ref),
                     pe = std::fabs(score(perturbed) - fp_ref) / std::fabs(fp_ref);
        std::printf("  %s bf16: score rel %.3g, perturbed score rel %.3g, gradient cosine to fp32 reference %.5f\n",
                    v.name.c_str(), se, pe, cosine);
        CHECK(se <= 2e-2);
        CHECK(pe <= 2e-2);
        CHECK(cosine >= 0.95);   // the ReLU masks come from the bf16 forward (backbone-cos: 0.977)
    }
}
