// Box arithmetic with Python semantics (round, map_box_back, clip_box) and the crop
// geometry of sample_target: borders, the "+1" quirk, windows outside the frame, bad boxes.
// (Pixel-exactness of the crops against OpenCV is in test_resize.)
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "tracker/core/box.h"
#include "tracker/core/crop.h"

using namespace exot;

namespace {

Image gradient_image(int w, int h) {
    Image im;
    im.width = w;
    im.height = h;
    im.rgb.resize(static_cast<size_t>(w) * h * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            uint8_t* p = im.rgb.data() + (static_cast<size_t>(y) * w + x) * 3;
            p[0] = static_cast<uint8_t>(1 + x % 250);
            p[1] = static_cast<uint8_t>(1 + y % 250);
            p[2] = static_cast<uint8_t>(1 + (x + y) % 250);
        }
    return im;
}

}  // namespace

TEST_CASE("python_round rounds half to even") {
    CHECK(python_round(0.5) == 0.0);
    CHECK(python_round(1.5) == 2.0);
    CHECK(python_round(2.5) == 2.0);
    CHECK(python_round(3.5) == 4.0);
    CHECK(python_round(-0.5) == 0.0);
    CHECK(python_round(-1.5) == -2.0);
    CHECK(python_round(-2.5) == -2.0);
    CHECK(python_round(2.4999999999999996) == 2.0);
    CHECK(python_round(0.49999999999999994) == 0.0);  // floor(x + 0.5) would give 1
    CHECK(python_round(-3.7) == -4.0);
    CHECK(python_round(1e16 + 2) == 1e16 + 2);
    CHECK(python_round(4503599627370497.0) == 4503599627370497.0);
}

TEST_CASE("map_box_back: float32 scaling, then doubles around the state's centre") {
    const Box state{100, 50, 20, 40};
    const double rf = 320.0 / 292.0;
    // The crop centre maps to the state's centre.
    const float centre[4] = {0.5f, 0.5f, 0.25f, 0.125f};
    const Box b = map_box_back(centre, state, rf, 320);
    const double w = static_cast<double>((0.25f * 320.f) / static_cast<float>(rf));
    const double h = static_cast<double>((0.125f * 320.f) / static_cast<float>(rf));
    const double half = 0.5 * 320 / rf;
    const double cx = static_cast<double>((0.5f * 320.f) / static_cast<float>(rf)) + (110.0 - half);
    const double cy = static_cast<double>((0.5f * 320.f) / static_cast<float>(rf)) + (70.0 - half);
    CHECK(b.w == w);
    CHECK(b.h == h);
    CHECK(b.x == cx - 0.5 * w);
    CHECK(b.y == cy - 0.5 * h);
    CHECK(std::abs((b.x + 0.5 * b.w) - 110.0) < 1e-4);
    // The float32 product differs from the double one: the function must use float32.
    const float p[4] = {0.3489680290222168f, 0.2103833258152008f, 0.10802078247070312f, -0.08591467142105103f};
    const Box q = map_box_back(p, Box{85, 127, 68, 50}, 320.0 / 292.0, 320);
    const float rf32 = static_cast<float>(320.0 / 292.0);
    const double got[4] = {q.x + 0.5 * q.w, q.y + 0.5 * q.h, q.w, q.h};
    const double half_side = 0.5 * 320 / (320.0 / 292.0);
    const double off[4] = {85 + 34 - half_side, 127 + 25 - half_side, 0, 0};
    int differs_from_double = 0;
    for (int i = 0; i < 4; ++i) {
        const double f32 = static_cast<double>((p[i] * 320.f) / rf32);
        CHECK(std::abs(got[i] - (f32 + off[i])) < 1e-12);
        differs_from_double += std::abs(f32 - static_cast<double>(p[i]) * 320.0 / (320.0 / 292.0)) > 1e-7;
    }
    CHECK(differs_from_double > 0);
    CHECK(q.h < 0);  // negative sizes pass through unchanged
}

TEST_CASE("clip_box keeps a margin inside the frame") {
    const int H = 240, W = 320;
    auto same = [](const Box& a, const Box& b) { return a.x == b.x && a.y == b.y && a.w == b.w && a.h == b.h; };
    CHECK(same(clip_box(Box{10, 20, 30, 40}, H, W), Box{10, 20, 30, 40}));
    // Off the left/top: corner clamped to 0, far corner kept.
    CHECK(same(clip_box(Box{-15, -5, 30, 40}, H, W), Box{0, 0, 15, 35}));
    // Off the right/bottom: x1 at most W-10, far corner at most W; at least 10 wide.
    CHECK(same(clip_box(Box{315, 235, 30, 40}, H, W), Box{310, 230, 10, 10}));
    CHECK(same(clip_box(Box{500, 400, 30, 40}, H, W), Box{310, 230, 10, 10}));
    CHECK(same(clip_box(Box{-500, -400, 30, 40}, H, W), Box{0, 0, 10, 10}));
    // Larger than the frame: the whole frame.
    CHECK(same(clip_box(Box{-100, -100, 1000, 1000}, H, W), Box{0, 0, 320, 240}));
    // Negative sizes become the minimum.
    CHECK(same(clip_box(Box{100, 100, -31.5, -10}, H, W), Box{100, 100, 10, 10}));
    CHECK(same(clip_box(Box{100.25, 50.5, 5, 3}, H, W), Box{100.25, 50.5, 10, 10}));
    // Python min/max keep the bound when a coordinate is NaN.
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const Box n = clip_box(Box{nan, 20, 30, 40}, H, W);
    CHECK(n.x == 0);
    CHECK(n.w == 10);
    CHECK(n.y == 20);
    CHECK(n.h == 40);
    CHECK(same(clip_box(Box{5, 5, 30, 40}, H, W, 0), Box{5, 5, 30, 40}));
}

TEST_CASE("sample_target geometry follows the upstream rules") {
    const Image im = gradient_image(320, 240);
    SUBCASE("inside the frame, window == output size: an exact copy, no padding") {
        // sqrt(32*32)*2 = 64 = out: cv::resize copies.
        const Crop c = sample_target(im, Box{100, 80, 32, 32}, 2.0, 64);
        CHECK(c.geometry.crop_size == 64);
        CHECK(c.geometry.x1 == 84);
        CHECK(c.geometry.y1 == 64);
        CHECK(c.geometry.pad_left + c.geometry.pad_top + c.geometry.pad_right + c.geometry.pad_bottom == 0);
        CHECK(c.resize_factor == 1.0);
        bool same = true, unmasked = true;
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x) {
                for (int k = 0; k < 3; ++k)
                    same &= c.rgb[(static_cast<size_t>(y) * 64 + x) * 3 + k] == im.row(64 + y)[(84 + x) * 3 + k];
                unmasked &= c.mask[static_cast<size_t>(y) * 64 + x] == 0;
            }
        CHECK(same);
        CHECK(unmasked);
    }
    SUBCASE("ceil of the side and round half to even of the corner") {
        // sqrt(10*10)*2.05 = 20.5 -> 21; x1 = round(5 + 5 - 10.5) = round(-0.5) = 0 (even).
        const Crop c = sample_target(im, Box{5, 7, 10, 10}, 2.05, 16);
        CHECK(c.geometry.crop_size == 21);
        CHECK(c.geometry.x1 == 0);
        CHECK(c.geometry.y1 == 2);  // round(1.5) = 2
        CHECK(c.geometry.pad_left == 0);
        CHECK(c.resize_factor == 16.0 / 21.0);
    }
    SUBCASE("window ending exactly at the right/bottom edge drops the last column/row") {
        // Window [256, 320) x [176, 240): x2 == W, so pad_right = 1 and column 319 is black.
        const Crop c = sample_target(im, Box{272, 192, 32, 32}, 2.0, 64);
        CHECK(c.geometry.x1 == 256);
        CHECK(c.geometry.y1 == 176);
        CHECK(c.geometry.pad_right == 1);
        CHECK(c.geometry.pad_bottom == 1);
        CHECK(c.geometry.pad_left == 0);
        CHECK(c.geometry.pad_top == 0);
        for (int y = 0; y < 63; ++y) {
            CHECK(c.rgb[(static_cast<size_t>(y) * 64 + 62) * 3] == im.row(176 + y)[318 * 3]);
            CHECK(c.rgb[(static_cast<size_t>(y) * 64 + 63) * 3] == 0);
            CHECK(c.mask[static_cast<size_t>(y) * 64 + 63] == 1);
            CHECK(c.mask[static_cast<size_t>(y) * 64 + 62] == 0);
        }
        for (int x = 0; x < 64; ++x) CHECK(c.mask[63 * 64 + x] == 1);
    }
    SUBCASE("window one pixel short of the edge is not padded") {
        const Crop c = sample_target(im, Box{271, 191, 32, 32}, 2.0, 64);
        CHECK(c.geometry.x1 == 255);
        CHECK(c.geometry.pad_right == 0);
        CHECK(c.geometry.pad_bottom == 0);
    }
    SUBCASE("window over the top-left corner") {
        const Crop c = sample_target(im, Box{-20, -10, 32, 32}, 2.0, 64);
        CHECK(c.geometry.x1 == -36);
        CHECK(c.geometry.y1 == -26);
        CHECK(c.geometry.pad_left == 36);
        CHECK(c.geometry.pad_top == 26);
        CHECK(c.rgb[(26 * 64 + 36) * 3] == im.row(0)[0]);
        CHECK(c.rgb[(26 * 64 + 35) * 3] == 0);
        CHECK(c.mask[26 * 64 + 35] == 1);
        CHECK(c.mask[25 * 64 + 36] == 1);
        CHECK(c.mask[26 * 64 + 36] == 0);
    }
    SUBCASE("a window larger than the frame is padded on all four sides") {
        const Crop c = sample_target(im, Box{60, 20, 200, 200}, 5.0, 320);
        CHECK(c.geometry.crop_size == 1000);
        CHECK(c.geometry.pad_left > 0);
        CHECK(c.geometry.pad_top > 0);
        CHECK(c.geometry.pad_right > 0);
        CHECK(c.geometry.pad_bottom > 0);
        CHECK(c.mask[0] == 1);
        CHECK(c.mask[160 * 320 + 160] == 0);
    }
    SUBCASE("windows with no frame pixel are all black and all padding") {
        for (const Box& b : {Box{1000, 50, 20, 20}, Box{-1000, 50, 20, 20}, Box{50, 900, 20, 20},
                             Box{50, -900, 20, 20}, Box{330, 250, 10, 10}}) {
            const Crop c = sample_target(im, b, 2.0, 128);
            size_t lit = 0, unmasked = 0;
            for (uint8_t v : c.rgb) lit += v != 0;
            for (uint8_t v : c.mask) unmasked += v != 1;
            CHECK(lit == 0);
            CHECK(unmasked == 0);
        }
    }
    SUBCASE("reusing a Crop gives the same result") {
        Crop c;
        sample_target(im, Box{-20, -10, 100, 40}, 5.0, 320, c);
        sample_target(im, Box{100, 80, 32, 32}, 2.0, 128, c);
        const Crop fresh = sample_target(im, Box{100, 80, 32, 32}, 2.0, 128);
        CHECK(c.rgb == fresh.rgb);
        CHECK(c.mask == fresh.mask);
        CHECK(c.size == 128);
    }
}

TEST_CASE("sample_target rejects invalid boxes and arguments") {
    const Image im = gradient_image(32, 24);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    for (const Box& b : {Box{0, 0, 0, 10}, Box{0, 0, 10, 0}, Box{0, 0, -5, 10}, Box{0, 0, -5, -5},
                         Box{nan, 0, 10, 10}, Box{0, nan, 10, 10}, Box{0, 0, nan, 10}, Box{0, 0, 10, inf},
                         Box{inf, 0, 10, 10}, Box{0, 0, 1e6, 1e6}, Box{1e12, 0, 10, 10}})
        CHECK_THROWS_AS(sample_target(im, b, 2.0, 128), std::invalid_argument);
    CHECK_THROWS_AS(sample_target(im, Box{1, 1, 10, 10}, 0.0, 128), std::invalid_argument);
    CHECK_THROWS_AS(sample_target(im, Box{1, 1, 10, 10}, nan, 128), std::invalid_argument);
    CHECK_THROWS_AS(sample_target(im, Box{1, 1, 10, 10}, 2.0, 0), std::invalid_argument);
    CHECK_THROWS_AS(sample_target(Image{}, Box{1, 1, 10, 10}, 2.0, 128), std::invalid_argument);
    // Tiny but valid: crop_sz = ceil(sqrt(1e-4) * 2) = 1.
    const Crop c = sample_target(im, Box{3, 3, 0.01, 0.01}, 2.0, 16);
    CHECK(c.geometry.crop_size == 1);
    CHECK(c.resize_factor == 16.0);
}
