// The OpenCV-free bilinear resize and sample_target against OpenCV itself: cv::resize for
// random images and sizes, and the upstream Python sample_target written out literally with
// cv::copyMakeBorder + cv::resize for crops that hit every border of the frame.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include "tracker/core/crop.h"
#include "tracker/core/resize_bilinear.h"

#ifdef EXOT_HAVE_OPENCV
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#endif

using namespace exot;

namespace {

std::vector<uint8_t> random_bytes(std::mt19937& rng, size_t n) {
    std::vector<uint8_t> v(n);
    for (auto& b : v) b = static_cast<uint8_t>(rng() & 0xff);
    return v;
}

}  // namespace

TEST_CASE("resize: constant images stay constant, equal sizes copy") {
    for (int v : {0, 1, 127, 254, 255}) {
        for (int cn : {1, 3}) {
            const int sw = 37, sh = 23, dw = 128, dh = 5;
            std::vector<uint8_t> src(static_cast<size_t>(sw) * sh * cn, static_cast<uint8_t>(v));
            std::vector<uint8_t> dst(static_cast<size_t>(dw) * dh * cn);
            resize_bilinear_u8(src.data(), sw, sh, static_cast<size_t>(sw) * cn, cn, dst.data(), dw, dh,
                               static_cast<size_t>(dw) * cn);
            for (uint8_t d : dst) REQUIRE(d == v);
        }
    }
    std::mt19937 rng(7);
    auto src = random_bytes(rng, 19 * 11 * 3);
    std::vector<uint8_t> dst(src.size());
    resize_bilinear_u8(src.data(), 19, 11, 19 * 3, 3, dst.data(), 19, 11, 19 * 3);
    CHECK(dst == src);
    CHECK_THROWS_AS(resize_bilinear_u8(src.data(), 0, 11, 0, 3, dst.data(), 19, 11, 57), std::invalid_argument);
    CHECK_THROWS_AS(resize_bilinear_u8(src.data(), 19, 11, 57, 5, dst.data(), 19, 11, 95), std::invalid_argument);
}

#ifdef EXOT_HAVE_OPENCV

namespace {

// Output sizes that matter: the tracker's 128 and 320, tiny, odd, and around the input size.
int pick_output(std::mt19937& rng, int in) {
    switch (rng() % 8) {
        case 0: return 128;
        case 1: return 320;
        case 2: return 1;
        case 3: return 1 + static_cast<int>(rng() % 7);
        case 4: return std::max(1, in + static_cast<int>(rng() % 5) - 2);
        case 5: return 1 + static_cast<int>(rng() % 400);
        case 6: return std::max(1, in / 2);
        default: return in * (2 + static_cast<int>(rng() % 3));
    }
}

}  // namespace

TEST_CASE("resize u8 is bit-exact with cv::resize INTER_LINEAR") {
    std::mt19937 rng(12345);
    int cases = 0;
    auto run = [&](int sw, int sh, int dw, int dh, int cn) {
        cv::Mat src(sh, sw, CV_MAKETYPE(CV_8U, cn));
        for (int y = 0; y < sh; ++y) {
            uint8_t* p = src.ptr<uint8_t>(y);
            for (int x = 0; x < sw * cn; ++x) p[x] = static_cast<uint8_t>(rng() & 0xff);
        }
        cv::Mat ref;
        cv::resize(src, ref, cv::Size(dw, dh), 0, 0, cv::INTER_LINEAR);
        // Padded output rows to exercise the stride.
        const size_t stride = static_cast<size_t>(dw) * cn + 5;
        std::vector<uint8_t> out(stride * dh, 0xAB);
        resize_bilinear_u8(src.data, sw, sh, src.step, cn, out.data(), dw, dh, stride);
        int bad = 0;
        for (int y = 0; y < dh; ++y)
            for (int x = 0; x < dw * cn; ++x) bad += out[static_cast<size_t>(y) * stride + x] != ref.ptr<uint8_t>(y)[x];
        if (bad) FAIL_CHECK(sw << "x" << sh << " -> " << dw << "x" << dh << " cn" << cn << ": " << bad << " bytes differ");
        ++cases;
    };
    // Fixed shapes: the tracker's crops (up, down, exact 2x, equal), 1-pixel images and lines.
    for (int cn : {1, 3, 4}) {
        for (int s : {1, 2, 3, 63, 64, 117, 128, 129, 255, 256, 257, 319, 320, 321, 639, 640, 641, 1000})
            for (int d : {128, 320}) run(s, s, d, d, cn);
        run(1, 1, 7, 3, cn);
        run(1, 9, 4, 4, cn);
        run(9, 1, 4, 4, cn);
        run(5, 5, 1, 1, cn);
        run(300, 2, 3, 300, cn);
    }
    // Random shapes, channel counts 1..4.
    for (int i = 0; i < 1500; ++i) {
        const int sw = 1 + static_cast<int>(rng() % ((i % 10 == 0) ? 700 : 90));
        const int sh = 1 + static_cast<int>(rng() % ((i % 10 == 0) ? 700 : 90));
        run(sw, sh, pick_output(rng, sw), pick_output(rng, sh), 1 + static_cast<int>(rng() % 4));
    }
    std::printf("resize u8: %d shapes bit-exact with cv::resize\n", cases);
}

TEST_CASE("resize f64 is bit-exact with cv::resize INTER_LINEAR") {
    std::mt19937 rng(777);
    int cases = 0;
    auto run = [&](int sw, int sh, int dw, int dh, int cn, bool binary) {
        cv::Mat src(sh, sw, CV_MAKETYPE(CV_64F, cn));
        for (int y = 0; y < sh; ++y) {
            double* p = src.ptr<double>(y);
            for (int x = 0; x < sw * cn; ++x)
                p[x] = binary ? double((rng() % 4) == 0) : std::ldexp(static_cast<double>(rng()), -20) - 2000.0;
        }
        cv::Mat ref;
        cv::resize(src, ref, cv::Size(dw, dh), 0, 0, cv::INTER_LINEAR);
        std::vector<double> out(static_cast<size_t>(dw) * dh * cn);
        resize_bilinear_f64(src.ptr<double>(0), sw, sh, src.step / sizeof(double), cn, out.data(), dw, dh,
                            static_cast<size_t>(dw) * cn);
        int bad = 0;
        for (int y = 0; y < dh; ++y)
            for (int x = 0; x < dw * cn; ++x) bad += out[static_cast<size_t>(y) * dw * cn + x] != ref.ptr<double>(y)[x];
        if (bad) FAIL_CHECK(sw << "x" << sh << " -> " << dw << "x" << dh << " cn" << cn << ": " << bad << " values differ");
        ++cases;
    };
    for (int s : {1, 2, 3, 117, 128, 256, 257, 320, 640, 641})
        for (int d : {128, 320}) run(s, s, d, d, 1, true);
    for (int i = 0; i < 800; ++i) {
        const int sw = 1 + static_cast<int>(rng() % 120), sh = 1 + static_cast<int>(rng() % 120);
        run(sw, sh, pick_output(rng, sw), pick_output(rng, sh), (i % 5 == 0) ? 2 : 1, (i % 2) == 0);
    }
    std::printf("resize f64: %d shapes bit-exact with cv::resize\n", cases);
}

namespace {

// Upstream sample_target written out as the Python does it (numpy slicing, copyMakeBorder,
// float64 ones mask, cv::resize). Returns false where upstream's slicing is not a crop of
// crop_sz pixels (the window holds no frame pixel), which our code defines as all padding.
struct PythonCrop {
    cv::Mat crop, mask;
    double resize_factor = 0;
    int x1 = 0, y1 = 0, crop_sz = 0, x1_pad = 0, y1_pad = 0, x2_pad = 0, y2_pad = 0;
};

// numpy a[start:stop] bounds for positive start, possibly negative stop.
bool numpy_slice(int start, int stop, int len, int& b, int& e) {
    if (stop < 0) stop += len;
    b = std::min(std::max(start, 0), len);
    e = std::min(std::max(stop, 0), len);
    return e > b;
}

bool python_sample_target(const cv::Mat& im, double x, double y, double w, double h, double factor, int out,
                          PythonCrop& r) {
    const int crop_sz = static_cast<int>(std::ceil(std::sqrt(w * h) * factor));
    const int x1 = static_cast<int>(std::nearbyint(x + 0.5 * w - crop_sz * 0.5));
    const int y1 = static_cast<int>(std::nearbyint(y + 0.5 * h - crop_sz * 0.5));
    const int x2 = x1 + crop_sz, y2 = y1 + crop_sz;
    const int x1_pad = std::max(0, -x1), x2_pad = std::max(x2 - im.cols + 1, 0);
    const int y1_pad = std::max(0, -y1), y2_pad = std::max(y2 - im.rows + 1, 0);
    r.x1 = x1, r.y1 = y1, r.crop_sz = crop_sz;
    r.x1_pad = x1_pad, r.y1_pad = y1_pad, r.x2_pad = x2_pad, r.y2_pad = y2_pad;
    r.resize_factor = static_cast<double>(out) / crop_sz;
    int rb, re, cb, ce;
    if (!numpy_slice(y1 + y1_pad, y2 - y2_pad, im.rows, rb, re) ||
        !numpy_slice(x1 + x1_pad, x2 - x2_pad, im.cols, cb, ce))
        return false;
    // A numpy slice reaches OpenCV as a standalone Mat: clone so copyMakeBorder cannot
    // borrow pixels outside the ROI.
    cv::Mat roi = im(cv::Range(rb, re), cv::Range(cb, ce)).clone();
    cv::Mat padded;
    cv::copyMakeBorder(roi, padded, y1_pad, y2_pad, x1_pad, x2_pad, cv::BORDER_CONSTANT, cv::Scalar::all(0));
    if (padded.rows != crop_sz || padded.cols != crop_sz) return false;
    cv::Mat att(padded.rows, padded.cols, CV_64FC1, cv::Scalar(1.0));
    att(cv::Range(y1_pad, padded.rows - y2_pad), cv::Range(x1_pad, padded.cols - x2_pad)).setTo(0.0);
    cv::resize(padded, r.crop, cv::Size(out, out));
    cv::Mat att_r;
    cv::resize(att, att_r, cv::Size(out, out));
    r.mask = att_r != 0.0;  // 255 where padding
    return true;
}

struct CropStats {
    int compared = 0, outside = 0, area_fast = 0, copied = 0;
    int border[4] = {0, 0, 0, 0};  // windows past the left, top, right, bottom frame edge
};

void compare_crop(const cv::Mat& im, const Box& b, double factor, int out, CropStats& st) {
    Image img;
    img.width = im.cols;
    img.height = im.rows;
    img.rgb.assign(im.data, im.data + im.total() * 3);
    const Crop ours = sample_target(img, b, factor, out);
    PythonCrop ref;
    const bool defined = python_sample_target(im, b.x, b.y, b.w, b.h, factor, out, ref);
    const CropGeometry& g = ours.geometry;
    REQUIRE(g.crop_size == ref.crop_sz);
    REQUIRE(g.x1 == ref.x1);
    REQUIRE(g.y1 == ref.y1);
    REQUIRE(g.pad_left == ref.x1_pad);
    REQUIRE(g.pad_top == ref.y1_pad);
    REQUIRE(g.pad_right == ref.x2_pad);
    REQUIRE(g.pad_bottom == ref.y2_pad);
    REQUIRE(ours.resize_factor == ref.resize_factor);
    REQUIRE(ours.rgb.size() == static_cast<size_t>(out) * out * 3);
    REQUIRE(ours.mask.size() == static_cast<size_t>(out) * out);
    if (!defined) {
        // No frame pixel in the window: all black, all padding.
        size_t lit = 0, unmasked = 0;
        for (uint8_t v : ours.rgb) lit += v != 0;
        for (uint8_t v : ours.mask) unmasked += v != 1;
        CHECK(lit == 0);
        CHECK(unmasked == 0);
        ++st.outside;
        return;
    }
    int bad_rgb = 0, bad_mask = 0;
    for (int yy = 0; yy < out; ++yy) {
        const uint8_t* rp = ref.crop.ptr<uint8_t>(yy);
        const uint8_t* mp = ref.mask.ptr<uint8_t>(yy);
        for (int xx = 0; xx < out * 3; ++xx) bad_rgb += ours.rgb[static_cast<size_t>(yy) * out * 3 + xx] != rp[xx];
        for (int xx = 0; xx < out; ++xx) bad_mask += ours.mask[static_cast<size_t>(yy) * out + xx] != (mp[xx] ? 1 : 0);
    }
    if (bad_rgb || bad_mask)
        FAIL_CHECK("frame " << im.cols << "x" << im.rows << " box (" << b.x << ", " << b.y << ", " << b.w << ", "
                            << b.h << ") factor " << factor << " out " << out << ": " << bad_rgb
                            << " crop bytes and " << bad_mask << " mask cells differ");
    ++st.compared;
    st.area_fast += ref.crop_sz == 2 * out;
    st.copied += ref.crop_sz == out;
    st.border[0] += ref.x1_pad > 0;
    st.border[1] += ref.y1_pad > 0;
    st.border[2] += ref.x2_pad > 0;
    st.border[3] += ref.y2_pad > 0;
}

cv::Mat random_frame(std::mt19937& rng, int w, int h) {
    cv::Mat im(h, w, CV_8UC3);
    for (int y = 0; y < h; ++y) {
        uint8_t* p = im.ptr<uint8_t>(y);
        for (int x = 0; x < w * 3; ++x) p[x] = static_cast<uint8_t>(rng() & 0xff);
    }
    return im;
}

}  // namespace

TEST_CASE("sample_target equals the upstream Python pipeline on OpenCV") {
    std::mt19937 rng(2024);
    CropStats st;
    const struct { double factor; int out; } kinds[] = {{2.0, 128}, {5.0, 320}};

    // Systematic: a 320x240 frame, boxes touching / crossing / beyond each edge and corner.
    const cv::Mat frame = random_frame(rng, 320, 240);
    for (const auto& k : kinds) {
        for (double bw : {10.0, 31.5, 68.0, 128.0, 400.0}) {
            if (bw > 300 && k.factor > 2) continue;  // a 2000 px window costs the reference ~50 MB
            for (double cx : {-500.0, -40.0, -0.5, 0.0, 5.0, 100.25, 160.0, 300.0, 319.0, 319.5, 320.0, 360.0, 900.0})
                for (double cy : {-300.0, -0.5, 0.0, 7.0, 120.0, 239.0, 239.5, 240.0, 700.0})
                    compare_crop(frame, Box{cx - bw / 2, cy - 0.37 * bw, bw, 0.74 * bw}, k.factor, k.out, st);
        }
        // Windows of exactly 2x and 1x the output size (OpenCV's area-fast and copy paths).
        for (double c : {0.0, 64.0, 100.0, 200.0, 319.0})
            for (double s : {k.out / k.factor, 2 * k.out / k.factor})
                compare_crop(frame, Box{c - s / 2, c * 0.75 - s / 2, s, s}, k.factor, k.out, st);
    }
    // Random frames (odd sizes, 1-pixel wide/high) and random boxes, some far outside.
    for (int i = 0; i < 600; ++i) {
        const int w = (i % 17 == 0) ? 1 : 1 + static_cast<int>(rng() % 400);
        const int h = (i % 19 == 0) ? 1 : 1 + static_cast<int>(rng() % 300);
        const cv::Mat im = random_frame(rng, w, h);
        for (int j = 0; j < 3; ++j) {
            std::uniform_real_distribution<double> pos(-0.6, 1.6), size(0.05, 1.0);
            const double bw = std::max(0.3, size(rng) * w), bh = std::max(0.3, size(rng) * h);
            const Box b{pos(rng) * w - bw / 2, pos(rng) * h - bh / 2, bw, bh};
            const auto& k = kinds[rng() % 2];
            compare_crop(im, b, k.factor, k.out, st);
        }
    }
    std::printf("sample_target: %d crops identical to the Python pipeline (%d exact 2x, %d 1x; past left %d, "
                "top %d, right %d, bottom %d), %d windows with no frame pixel\n",
                st.compared, st.area_fast, st.copied, st.border[0], st.border[1], st.border[2], st.border[3],
                st.outside);
    CHECK(st.area_fast > 0);
    CHECK(st.copied > 0);
    for (int e = 0; e < 4; ++e) CHECK(st.border[e] > 0);
    CHECK(st.outside > 0);
}

#else

TEST_CASE("resize vs OpenCV: skipped") {
    MESSAGE("OpenCV (libopencv-dev) not found at configure time: bit-exactness against cv::resize not tested");
}

#endif
