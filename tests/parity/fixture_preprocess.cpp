// Image side of the tracker against the upstream reference tensors of clip_a: template and
// search crops, normalised inputs, padding masks, feature masks, position encodings, and
// map_box_back + clip_box on every frame of the reference run.
#include "tests/parity/fixture_main.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/kernel_checks.h"
#include "tests/support/position_encoding_reference.h"
#include "tracker/core/box.h"
#include "tracker/core/crop.h"
#include "tracker/io/image_codec.h"
#include "tracker/model/position_encoding.h"
#include "tracker/core/preprocess.h"

using namespace exot;

namespace {

const Normalization kNorm{{0.485f, 0.456f, 0.406f}, {0.229f, 0.224f, 0.225f}};

std::string clip_dir() { return exot_test::fixtures_dir() + "/clip_a"; }
std::string tensor_path(const std::string& name) { return clip_dir() + "/reference/tensors/" + name; }

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, sep)) out.push_back(item);
    return out;
}

Box read_init_box() {
    std::ifstream f(clip_dir() + "/init.txt");
    std::string line;
    REQUIRE(std::getline(f, line));
    const auto v = split(line, ',');
    REQUIRE(v.size() == 4);
    return Box{std::stod(v[0]), std::stod(v[1]), std::stod(v[2]), std::stod(v[3])};
}

// frames.tsv as column name -> value per row.
struct FramesTable {
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;
    double num(size_t row, const std::string& col) const {
        for (size_t i = 0; i < header.size(); ++i)
            if (header[i] == col) return std::stod(rows[row][i]);
        FAIL("frames.tsv has no column " << col);
        return 0;
    }
};

FramesTable read_frames() {
    std::ifstream f(clip_dir() + "/reference/frames.tsv");
    REQUIRE(f.good());
    FramesTable t;
    std::string line;
    REQUIRE(std::getline(f, line));
    t.header = split(line, '\t');
    while (std::getline(f, line))
        if (!line.empty()) t.rows.push_back(split(line, '\t'));
    return t;
}

// NCHW [1, 3, s, s] -> NHWC [s, s, 3].
std::vector<float> nchw_to_nhwc(const std::vector<float>& v, int c, int hw) {
    std::vector<float> out(v.size());
    for (int ch = 0; ch < c; ++ch)
        for (int i = 0; i < hw; ++i) out[static_cast<size_t>(i) * c + ch] = v[static_cast<size_t>(ch) * hw + i];
    return out;
}

// Crop of `frame` around `state` compared with every frame-1 reference tensor of `prefix`.
void check_crop_against_reference(const std::string& prefix, const std::string& frame_file, const Box& state,
                                  double factor, int size) {
    const Image frame = load_image(clip_dir() + "/" + frame_file);
    REQUIRE(frame.width == 320);
    REQUIRE(frame.height == 240);
    const Crop crop = sample_target(frame, state, factor, size);
    const size_t n = static_cast<size_t>(size) * size;

    const Image ref_crop = load_image(tensor_path(prefix + "_crop.png"));
    REQUIRE(ref_crop.width == size);
    REQUIRE(ref_crop.height == size);
    size_t crop_diff = 0;
    int crop_max = 0;
    for (size_t i = 0; i < n * 3; ++i) {
        const int d = std::abs(int(crop.rgb[i]) - int(ref_crop.rgb[i]));
        crop_diff += d != 0;
        crop_max = std::max(crop_max, d);
    }

    const auto ref_input = nchw_to_nhwc(exot_test::read_f32(tensor_path(prefix + "_input.bin")), 3, int(n));
    REQUIRE(ref_input.size() == n * 3);
    const auto input = normalize_rgb(crop.rgb.data(), n, kNorm);
    const double input_err = exot_test::max_abs_diff(input.data(), ref_input.data(), n * 3);

    const auto ref_mask = exot_test::read_f32(tensor_path(prefix + "_mask_input.bin"));
    REQUIRE(ref_mask.size() == n);
    size_t mask_diff = 0, padded = 0;
    for (size_t i = 0; i < n; ++i) {
        mask_diff += (crop.mask[i] != 0) != (ref_mask[i] != 0.f);
        padded += crop.mask[i];
    }

    const int hf = size / 16;
    const size_t nf = static_cast<size_t>(hf) * hf;
    const auto fmask = feature_mask(crop.mask.data(), size, size, hf, hf);
    const auto ref_fmask = exot_test::read_f32(tensor_path(prefix + "_mask.bin"));
    REQUIRE(ref_fmask.size() == nf);
    size_t fmask_diff = 0;
    for (size_t i = 0; i < nf; ++i) fmask_diff += (fmask[i] != 0) != (ref_fmask[i] != 0.f);

    const auto pos = sine_position_encoding(fmask.data(), hf, hf);
    const auto ref_pos = exot_test::read_f32(tensor_path(prefix + "_pos.bin"));
    REQUIRE(ref_pos.size() == nf * kPosChannels);
    const double pos_err = exot_test::max_abs_diff(pos.data(), ref_pos.data(), pos.size());

    std::printf("%s: crop %dx%d around (%g, %g, %g, %g) crop_sz %d; crop bytes differing %zu (max %d); "
                "input max|err| %.3g; mask cells differing %zu (%zu padded); feature mask differing %zu; "
                "pos max|err| %.3g\n",
                prefix.c_str(), size, size, state.x, state.y, state.w, state.h, crop.geometry.crop_size, crop_diff,
                crop_max, input_err, mask_diff, padded, fmask_diff, pos_err);
    CHECK(crop_diff == 0);
    CHECK(input_err == 0.0);
    CHECK(mask_diff == 0);
    CHECK(fmask_diff == 0);
    CHECK(pos_err <= 1e-6);
}

}  // namespace

TEST_CASE("template crop, input, masks and position encoding match the reference") {
    check_crop_against_reference("template", "frame_0000.png", read_init_box(), 2.0, 128);
}

TEST_CASE("search crop, input, masks and position encoding match the reference (frame 1)") {
    const FramesTable t = read_frames();
    REQUIRE(!t.rows.empty());
    REQUIRE(t.num(0, "frame") == 1);
    const Box state{t.num(0, "crop_x"), t.num(0, "crop_y"), t.num(0, "crop_w"), t.num(0, "crop_h")};
    check_crop_against_reference("search", "frame_0001.png", state, 5.0, 320);
}

TEST_CASE("map_box_back + clip_box reproduce every frame of the reference run") {
    const FramesTable t = read_frames();
    REQUIRE(t.rows.size() == 31);
    const Image frame0 = load_image(clip_dir() + "/frame_0000.png");
    double max_rel = 0;
    int rows_with_search_padding = 0;
    for (size_t r = 0; r < t.rows.size(); ++r) {
        const Box state{t.num(r, "crop_x"), t.num(r, "crop_y"), t.num(r, "crop_w"), t.num(r, "crop_h")};
        const double rf = t.num(r, "resize_factor");
        // The crop the reference took around this state has the recorded resize factor.
        const Crop crop = sample_target(frame0, state, 5.0, 320);
        CHECK(crop.resize_factor == rf);
        rows_with_search_padding += crop.geometry.pad_left + crop.geometry.pad_top + crop.geometry.pad_right +
                                        crop.geometry.pad_bottom > 0;

        const float pred[4] = {static_cast<float>(t.num(r, "pred_cx")), static_cast<float>(t.num(r, "pred_cy")),
                               static_cast<float>(t.num(r, "pred_w")), static_cast<float>(t.num(r, "pred_h"))};
        const Box out = clip_box(map_box_back(pred, state, rf, 320), 240, 320, 10);
        const double ref[4] = {t.num(r, "x"), t.num(r, "y"), t.num(r, "w"), t.num(r, "h")};
        const double got[4] = {out.x, out.y, out.w, out.h};
        for (int i = 0; i < 4; ++i) {
            const double rel = std::abs(got[i] - ref[i]) / std::max(1.0, std::abs(ref[i]));
            max_rel = std::max(max_rel, rel);
            CHECK_MESSAGE(rel <= 1e-9, "frame " << t.rows[r][0] << " component " << i << ": " << got[i]
                                                 << " vs " << ref[i]);
        }
        // Each output state is the next frame's crop state.
        if (r + 1 < t.rows.size()) {
            CHECK(t.num(r + 1, "crop_x") == ref[0]);
            CHECK(t.num(r + 1, "crop_w") == ref[2]);
        }
    }
    std::printf("map_box_back + clip_box: 31 frames, max relative error %.3g (%d search crops padded)\n", max_rel,
                rows_with_search_padding);
}

TEST_CASE("position encoding of a padded mask follows the cumulative-count formula") {
    // 5x7 feature mask with a fully padded column, a fully padded row and scattered cells.
    const int hf = 5, wf = 7;
    std::vector<uint8_t> m(hf * wf, 0);
    for (int i = 0; i < hf; ++i) m[i * wf + 6] = 1;
    for (int j = 0; j < wf; ++j) m[4 * wf + j] = 1;
    m[0] = m[2 * wf + 3] = 1;
    const auto pos = sine_position_encoding(m.data(), hf, wf);
    for (int i = 0; i < hf; ++i)
        for (int j = 0; j < wf; ++j) {
            const float* p = pos.data() + (i * wf + j) * kPosChannels;
            if (j == 6) CHECK((p[0] == 0.f && p[1] == 1.f));        // padded column: y embed 0
            if (i == 4) CHECK((p[128] == 0.f && p[129] == 1.f));    // padded row: x embed 0
        }
    CHECK(exot_test::sine_position_encoding_error(pos.data(), m.data(), hf, wf, kPosChannels) < 2e-6);
    // Nearest downsampling picks mask[16 i, 16 j].
    std::vector<uint8_t> big(320 * 320, 0);
    big[16 * 320 * 3 + 16 * 5] = 1;    // sampled
    big[16 * 320 * 3 + 16 * 5 + 1] = 1; // not sampled
    big[(16 * 7 + 15) * 320] = 1;       // not sampled
    const auto f = feature_mask(big.data(), 320, 320, 20, 20);
    int ones = 0;
    for (uint8_t v : f) ones += v;
    CHECK(ones == 1);
    CHECK(f[3 * 20 + 5] == 1);
}
