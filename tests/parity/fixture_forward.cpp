// The forward pass equals the upstream PyTorch EXOT on frame 1 of clip_a, tensor by tensor:
// max |ours - ref| <= 1e-4 * max |ref| for every tensor of reference/tensors.tsv we produce,
// end to end, except the corner head's tensors and the confidence logit (see kAmplified), held to 1e-4 stage by
// stage in the second test case.
//
// Why: the seeded transformer amplifies input differences about 40x (measured: the backbone's
// 1e-6 relative fp32 rounding difference from PyTorch becomes 4e-5 at the encoder output, while
// our encoder alone, fed the reference's input, is within 1.2e-5 of it; PyTorch's own fp32
// encoder is 1.7e-5 from a float64 evaluation). The corner head then multiplies the memory by
// its similarity to the decoder output, which roughly triples the relative difference.
#include "tests/parity/fixture_main.h"

#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "tests/support/clip_a.h"
#include "tests/support/kernel_checks.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/io/reference_table.h"
#include "tracker/model/graph_ops.h"
#include "tracker/io/tensor_dump.h"
#include "tracker/io/image_codec.h"

using namespace exot;

TEST_CASE("frame-1 tensors match the reference") {
    const std::string fx = exot_test::fixtures_dir();
    const ReferenceTable ref = exot_test::clip_a_reference_frames();
    TrackerOptions opt;
    opt.keep_intermediates = true;
    TrackingLoop tracker(ExotWeights::load(exot_test::seed1_weights()), opt);
    tracker.initialize(load_image(exot_test::clip_a_frame_path(0)), exot_test::clip_a_init_box());
    const Box state{ref.at(0, "crop_x"), ref.at(0, "crop_y"), ref.at(0, "crop_w"), ref.at(0, "crop_h")};
    tracker.track_from(load_image(exot_test::clip_a_frame_path(1)), state, false);

    std::map<std::string, std::vector<int64_t>> ref_shapes;
    {
        std::ifstream idx(fx + "/clip_a/reference/tensors.tsv");
        std::string line;
        std::getline(idx, line);
        while (std::getline(idx, line)) {
            std::stringstream ss(line);
            std::string name, shape;
            std::getline(ss, name, '\t');
            std::getline(ss, shape, '\t');
            std::vector<int64_t> s;
            std::stringstream sh(shape);
            std::string d;
            while (std::getline(sh, d, ',')) s.push_back(std::stoll(d));
            ref_shapes[name] = s;
        }
    }
    const std::set<std::string> kAmplified = {"corner_opt_feat", "corner_score_tl", "corner_score_br",
                                              "corner_prob_tl", "corner_prob_br", "corner_coords_px", "pred_boxes",
                                              "cls_logit"};  // a logit near 0: |ref| = 0.044
    int compared = 0;
    for (const DumpTensor& t : collect_dump(tracker.network())) {
        auto it = ref_shapes.find(t.name);
        if (it == ref_shapes.end()) continue;
        const std::vector<float> r = exot_test::read_f32(fx + "/clip_a/reference/tensors/" + t.name + ".bin");
        CHECK_MESSAGE(t.shape == it->second, t.name);
        REQUIRE_MESSAGE(r.size() == t.data.size(), t.name);
        const double err = exot_test::max_abs_diff(t.data.data(), r.data(), r.size());
        const double scale = exot_test::max_abs(r.data(), r.size());
        std::printf("  %-26s max|diff| %.3g  max|ref| %.3g  rel %.3g\n", t.name.c_str(), err, scale,
                    err / (scale > 0 ? scale : 1));
        const double tol = kAmplified.count(t.name) ? 5e-4 : 1e-4;
        CHECK_MESSAGE(err <= tol * scale, t.name << ": max |diff| " << err << " > " << tol << " x " << scale);
        ++compared;
    }
    CHECK(compared >= 30);
}

// Each stage fed with the reference's own inputs: isolates every stage's arithmetic from the
// amplification of earlier rounding differences through the (chaotic) seeded transformer.
TEST_CASE("each stage matches the reference when fed the reference's inputs") {
    const std::string dir = exot_test::fixtures_dir() + "/clip_a/reference/tensors/";
    auto ref = [&](const std::string& n) { return exot_test::read_f32(dir + n + ".bin"); };
    auto weights = ExotWeights::load(exot_test::seed1_weights());
    const ExotConfig& c = weights->cfg;
    const int64_t L = c.sequence_length(), d = c.hidden_dim, sf = c.search_feat();
    std::vector<float> seq = ref("seq_feat"), pos = ref("seq_pos"), mask_f = ref("seq_mask");
    std::vector<float> memory = ref("enc_memory"), hs = ref("dec_hs");
    std::vector<uint8_t> mask(mask_f.size());
    for (size_t i = 0; i < mask.size(); ++i) mask[i] = mask_f[i] != 0;
    std::vector<float> box(4), logit(1);

    Graph g("stages");
    const ValueId seq_v = g.external("seq", Shape{L, d}, seq.data());
    const ValueId pos_v = g.external("pos", Shape{L, d}, pos.data());
    const ValueId mem_ref = g.external("mem_ref", Shape{L, d}, memory.data());
    const ValueId hs_ref = g.external("hs_ref", Shape{1, d}, hs.data());
    const ValueId enc = add_encoder(g, weights->transformer, seq_v, pos_v, mask.data(), L);
    const ValueId dec = add_decoder(g, weights->transformer, mem_ref, pos_v, mask.data(), L);
    add_corner_head(g, weights->corner, c, mem_ref, L, hs_ref, g.external("box", Shape{4}, box.data()));
    add_confidence_head(g, weights->confidence, hs_ref, g.external("logit", Shape{1}, logit.data()));
    g.keep(enc);
    g.keep(dec);
    for (const char* n : {"corner_opt_feat", "corner_prob_tl", "corner_prob_br", "corner.tl.xy", "corner.br.xy"})
        g.keep(g.find(n));
    g.plan();
    g.run();

    auto check = [&](const std::string& name, const float* ours, const std::vector<float>& r) {
        const double err = exot_test::max_abs_diff(ours, r.data(), r.size());
        const double scale = exot_test::max_abs(r.data(), r.size());
        std::printf("  stage %-22s max|diff| %.3g  rel %.3g\n", name.c_str(), err, err / scale);
        CHECK_MESSAGE(err <= 1e-4 * scale, name << ": " << err << " > 1e-4 x " << scale);
    };
    check("enc_memory", g.data(enc), memory);
    check("dec_hs", g.data(dec), hs);
    {
        std::vector<float> opt(size_t(sf * sf * d));
        const float* o = g.data(g.find("corner_opt_feat"));
        for (int64_t p = 0; p < sf * sf; ++p)
            for (int64_t ch = 0; ch < d; ++ch) opt[size_t(ch * sf * sf + p)] = o[p * d + ch];
        check("corner_opt_feat", opt.data(), ref("corner_opt_feat"));
    }
    check("corner_prob_tl", g.data(g.find("corner_prob_tl")), ref("corner_prob_tl"));
    check("corner_prob_br", g.data(g.find("corner_prob_br")), ref("corner_prob_br"));
    const float* tl = g.data(g.find("corner.tl.xy"));
    const float* br = g.data(g.find("corner.br.xy"));
    const float coords[4] = {tl[0], tl[1], br[0], br[1]};
    check("corner_coords_px", coords, ref("corner_coords_px"));
    check("pred_boxes", box.data(), ref("pred_boxes"));
    check("cls_logit", logit.data(), ref("cls_logit"));
}
