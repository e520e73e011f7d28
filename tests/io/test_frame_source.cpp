// Frame sources: folders (order, grayscale and alpha PNGs, empty, a corrupt frame), video files
// written here with OpenCV (colour order, grayscale, empty and junk files), cameras that do
// not exist, the OpenCV frame conversion, and the camera-format helpers (YUYV against
// OpenCV's cvtColor, MJPEG without Huffman tables).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#if EXOT_TEST_VIDEOIO
#include <opencv2/videoio.hpp>
#endif

#include "tests/support/scratch_dir.h"
#include "tests/support/stb_write.h"
#include "tests/support/test_support.h"
#include "tracker/io/frame_source.h"
#include "tracker/io/image_codec.h"
#include "tracker/io/opencv_image.h"

namespace fs = std::filesystem;

namespace {

using namespace exot_test;

const ScratchDir scratch("frame_source");

// A deterministic test pattern with `channels` channels.
std::vector<uint8_t> pattern(int w, int h, int channels, int seed) {
    std::vector<uint8_t> px(size_t(w) * h * channels);
    uint32_t r = 2654435761u * uint32_t(seed + 1);
    for (auto& v : px) {
        r = r * 1664525u + 1013904223u;
        v = uint8_t(r >> 24);
    }
    return px;
}

}  // namespace

TEST_CASE("a folder source yields its frames in name order as RGB, gray and alpha converted") {
    const std::string dir = scratch.fresh("folder");
    const int w = 13, h = 7;  // odd sizes: no row padding assumptions
    const auto rgb = pattern(w, h, 3, 1), gray = pattern(w, h, 1, 2), rgba = pattern(w, h, 4, 3);
    REQUIRE(stbi_write_png((dir + "/b_gray.png").c_str(), w, h, 1, gray.data(), w));
    REQUIRE(stbi_write_png((dir + "/a_rgb.png").c_str(), w, h, 3, rgb.data(), w * 3));
    REQUIRE(stbi_write_png((dir + "/c_rgba.PNG").c_str(), w, h, 4, rgba.data(), w * 4));
    std::ofstream(dir + "/notes.txt") << "not a frame";
    fs::create_directories(dir + "/sub.png");  // a folder with a frame-like name is skipped

    auto src = exot::make_frame_source(dir, -1);
    CHECK(contains(src->describe(), "3 frames"));
    CHECK(src->folder() == dir);
    CHECK_FALSE(src->live());
    exot::Image im;
    std::string name;

    REQUIRE(src->next(im, &name));
    CHECK(name == "a_rgb.png");
    REQUIRE(im.width == w);
    REQUIRE(im.height == h);
    CHECK(im.rgb == rgb);

    REQUIRE(src->next(im, &name));
    CHECK(name == "b_gray.png");
    for (size_t i = 0; i < size_t(w) * h; ++i) {
        REQUIRE(im.rgb[3 * i] == gray[i]);
        REQUIRE(im.rgb[3 * i + 1] == gray[i]);
        REQUIRE(im.rgb[3 * i + 2] == gray[i]);
    }

    REQUIRE(src->next(im, nullptr));
    for (size_t i = 0; i < size_t(w) * h; ++i)
        for (int c = 0; c < 3; ++c) REQUIRE(im.rgb[3 * i + c] == rgba[4 * i + c]);

    CHECK_FALSE(src->next(im, &name));
    CHECK_FALSE(src->next(im, &name));
}

TEST_CASE("folder errors: empty folder, missing path, and a corrupt frame named when reached") {
    const std::string empty = scratch.fresh("empty");
    std::ofstream(empty + "/readme.txt") << "no frames here";
    CHECK(contains(error_of<std::exception>([&] { exot::make_frame_source(empty, -1); }), "no PNG or JPEG frames"));
    CHECK(contains(error_of<std::exception>([&] { exot::make_frame_source(scratch.path() + "/missing", -1); }),
                   "no such folder"));

    const std::string dir = scratch.fresh("corrupt");
    const auto rgb = pattern(8, 8, 3, 4);
    REQUIRE(stbi_write_png((dir + "/f0.png").c_str(), 8, 8, 3, rgb.data(), 24));
    std::ofstream(dir + "/f1.png") << "this is not a PNG file";
    REQUIRE(stbi_write_png((dir + "/f2.png").c_str(), 8, 8, 3, rgb.data(), 24));
    auto src = exot::make_frame_source(dir, -1);
    exot::Image im;
    REQUIRE(src->next(im, nullptr));
    const std::string err = error_of<std::exception>([&] { src->next(im, nullptr); });
    CHECK(contains(err, "f1.png"));
    CHECK(contains(err, "cannot decode"));
}

TEST_CASE("source selection: neither or both given, bad camera index") {
    CHECK_THROWS_AS(exot::make_frame_source("", -1), std::invalid_argument);
    CHECK_THROWS_AS(exot::make_frame_source(scratch.path(), 0), std::invalid_argument);
    CHECK_THROWS_AS(exot::open_camera_source(-1), std::invalid_argument);
    const std::string cam = error_of<std::exception>([] { exot::make_frame_source("", 99); });
    CHECK(contains(cam, "camera 99"));
    CHECK(contains(cam, "/dev/video99"));
    // The static build's V4L2 reader is compiled in both builds.
    const std::string v4l2 = error_of<std::exception>([] { exot::open_v4l2_camera(99); });
    CHECK(contains(v4l2, "camera 99: cannot open /dev/video99: no such device"));
    CHECK_THROWS_AS(exot::open_v4l2_camera(-2), std::invalid_argument);
}

TEST_CASE("video and camera frames are held to the same 2^26-pixel limit as image files") {
    const cv::Mat huge(8192, 8193, CV_8UC1, cv::Scalar(0));
    CHECK(contains(error_of<std::runtime_error>([&] { exot::image_from_mat(huge, "clip.avi#0"); }),
                   "clip.avi#0: frame is 8193x8192, more than the 67108864 pixels a frame may have"));
}

TEST_CASE("OpenCV frames convert to RGB: BGR, gray, BGRA, 16-bit, padded rows") {
    const int w = 5, h = 3;
    cv::Mat big(h, w + 3, CV_8UC3);
    cv::randu(big, 0, 256);
    const cv::Mat bgr = big(cv::Rect(1, 0, w, h));  // a view with row padding
    exot::Image im = exot::image_from_mat(bgr, "bgr");
    REQUIRE(im.width == w);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
            REQUIRE(im.row(y)[3 * x + 0] == p[2]);
            REQUIRE(im.row(y)[3 * x + 1] == p[1]);
            REQUIRE(im.row(y)[3 * x + 2] == p[0]);
        }
    cv::Mat gray(h, w, CV_8UC1);
    cv::randu(gray, 0, 256);
    im = exot::image_from_mat(gray, "gray");
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) REQUIRE(im.row(y)[3 * x + c] == gray.at<uint8_t>(y, x));
    cv::Mat bgra(h, w, CV_8UC4);
    cv::randu(bgra, 0, 256);
    im = exot::image_from_mat(bgra, "bgra");
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const cv::Vec4b p = bgra.at<cv::Vec4b>(y, x);
            REQUIRE(im.row(y)[3 * x + 0] == p[2]);
            REQUIRE(im.row(y)[3 * x + 2] == p[0]);
        }
    cv::Mat deep(h, w, CV_16UC3, cv::Scalar(0x1234, 0x5678, 0xff00));
    im = exot::image_from_mat(deep, "deep");
    CHECK(im.rgb[0] == 0xff);
    CHECK(im.rgb[1] == 0x56);
    CHECK(im.rgb[2] == 0x12);
    CHECK_THROWS_AS(exot::image_from_mat(cv::Mat(), "none"), std::runtime_error);
    CHECK_THROWS_AS(exot::image_from_mat(cv::Mat(2, 2, CV_8UC2), "two"), std::runtime_error);
}

#if EXOT_TEST_VIDEOIO
TEST_CASE("a video file written with OpenCV reads back as RGB frames in order") {
    REQUIRE(exot::video_files_supported());
    const std::string dir = scratch.fresh("video");
    const int w = 64, h = 48, n = 6;
    const std::string path = dir + "/clip.avi";
    {
        cv::VideoWriter vw(path, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, cv::Size(w, h), true);
        REQUIRE(vw.isOpened());
        for (int i = 0; i < n; ++i) {
            cv::Mat f(h, w, CV_8UC3, cv::Scalar(255, 0, 0));                              // BGR: blue
            f(cv::Rect(0, 0, w / 2, h)).setTo(cv::Scalar(0, 0, 255));                      // left half red
            f(cv::Rect(0, h - 8, w, 8)).setTo(cv::Scalar(40 * i, 40 * i, 40 * i));         // frame index as gray
            vw.write(f);
        }
    }
    auto src = exot::make_frame_source(path, -1);
    CHECK(contains(src->describe(), "video"));
    CHECK(src->folder().empty());
    CHECK(src->fps() == doctest::Approx(25).epsilon(0.01));
    exot::Image im;
    std::string name;
    for (int i = 0; i < n; ++i) {
        INFO("frame " << i);
        REQUIRE(src->next(im, &name));
        CHECK(name == "clip.avi#" + std::to_string(i));
        REQUIRE(im.width == w);
        REQUIRE(im.height == h);
        const uint8_t* left = im.row(h / 4) + 3 * (w / 8);
        const uint8_t* right = im.row(h / 4) + 3 * (7 * w / 8);
        CHECK(left[0] > 200);
        CHECK(left[2] < 60);
        CHECK(right[2] > 200);
        CHECK(right[0] < 60);
        const uint8_t* bottom = im.row(h - 4) + 3 * (w / 2);
        CHECK(std::abs(int(bottom[1]) - 40 * i) <= 12);
    }
    CHECK_FALSE(src->next(im, &name));
}

TEST_CASE("a grayscale video reads back as RGB with equal channels") {
    const std::string dir = scratch.fresh("video_gray");
    const std::string path = dir + "/gray.avi";
    {
        cv::VideoWriter vw(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, cv::Size(32, 32), false);
        REQUIRE(vw.isOpened());
        for (int i = 0; i < 3; ++i) vw.write(cv::Mat(32, 32, CV_8UC1, cv::Scalar(60 + 50 * i)));
    }
    auto src = exot::make_frame_source(path, -1);
    exot::Image im;
    for (int i = 0; i < 3; ++i) {
        REQUIRE(src->next(im, nullptr));
        const uint8_t* p = im.row(16) + 3 * 16;
        CHECK(std::abs(int(p[0]) - (60 + 50 * i)) <= 4);
        CHECK(std::abs(int(p[0]) - int(p[1])) <= 2);
        CHECK(std::abs(int(p[0]) - int(p[2])) <= 2);
    }
    CHECK_FALSE(src->next(im, nullptr));
}

TEST_CASE("empty and junk video files are clear errors naming the file") {
    const std::string dir = scratch.fresh("video_bad");
    std::ofstream(dir + "/zero.mp4");
    CHECK(contains(error_of<std::exception>([&] { exot::make_frame_source(dir + "/zero.mp4", -1); }),
                   "zero.mp4: video file is empty"));
    std::ofstream(dir + "/junk.mp4") << "definitely not a video container, just text";
    const std::string junk = error_of<std::exception>([&] { exot::make_frame_source(dir + "/junk.mp4", -1); });
    CHECK(contains(junk, "junk.mp4"));
    CHECK_FALSE(junk.empty());
    {
        cv::VideoWriter vw(dir + "/none.avi", cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, cv::Size(16, 16), true);
        REQUIRE(vw.isOpened());
    }  // closed without a single frame
    const std::string none = error_of<std::exception>([&] { exot::make_frame_source(dir + "/none.avi", -1); });
    CHECK(contains(none, "none.avi"));
    CHECK_FALSE(none.empty());
}
#else
TEST_CASE("without OpenCV videoio a video file is a clear error") {
    CHECK_FALSE(exot::video_files_supported());
    const std::string dir = scratch.fresh("video_static");
    std::ofstream(dir + "/clip.mp4") << "x";
    CHECK(contains(error_of<std::exception>([&] { exot::make_frame_source(dir + "/clip.mp4", -1); }),
                   "video files need the dynamic build (OpenCV videoio)"));
}
#endif

TEST_CASE("YUYV converts like OpenCV's COLOR_YUV2RGB_YUYV, with padded rows") {
    const int w = 10, h = 3;
    const size_t stride = w * 2 + 6;
    std::vector<uint8_t> yuyv = pattern(int(stride), h, 1, 7);
    std::vector<uint8_t> rgb(size_t(w) * h * 3);
    exot::yuyv_to_rgb(yuyv.data(), w, h, stride, rgb.data());
    const cv::Mat src(h, w, CV_8UC2, yuyv.data(), stride);
    cv::Mat ref;
    cv::cvtColor(src, ref, cv::COLOR_YUV2RGB_YUYV);
    int worst = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w * 3; ++x) worst = std::max(worst, std::abs(int(rgb[size_t(y) * w * 3 + x]) - int(ref.at<uint8_t>(y, x))));
    CHECK(worst <= 1);
    // Reference points of the BT.601 limited range: black, white, and saturated red.
    const uint8_t black_white_red[12] = {16, 128, 235, 128, 81, 90, 81, 240};
    uint8_t out[12];
    exot::yuyv_to_rgb(black_white_red, 2, 1, 4, out);
    CHECK(int(out[0]) == 0);
    CHECK(int(out[3]) == 255);
    CHECK(int(out[5]) == 255);
    exot::yuyv_to_rgb(black_white_red + 4, 2, 1, 4, out);
    CHECK(int(out[0]) >= 253);
    CHECK(int(out[1]) <= 2);
    CHECK(int(out[2]) <= 2);
}

namespace {

void append_bytes(void* ctx, void* data, int size) {
    auto* v = static_cast<std::vector<uint8_t>*>(ctx);
    v->insert(v->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
}

// The JPEG without its DHT segments, as many UVC cameras send MJPEG frames.
std::vector<uint8_t> strip_huffman_tables(const std::vector<uint8_t>& j) {
    std::vector<uint8_t> out(j.begin(), j.begin() + 2);
    size_t p = 2;
    while (p + 4 <= j.size() && j[p] == 0xff && j[p + 1] != 0xda) {
        const size_t len = (size_t(j[p + 2]) << 8) | j[p + 3];
        if (j[p + 1] != 0xc4) out.insert(out.end(), j.begin() + long(p), j.begin() + long(p + 2 + len));
        p += 2 + len;
    }
    out.insert(out.end(), j.begin() + long(p), j.end());
    return out;
}

}  // namespace

TEST_CASE("MJPEG frames without Huffman tables decode with the standard ones inserted") {
    const int w = 37, h = 21;
    std::vector<uint8_t> px(size_t(w) * h * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            uint8_t* p = &px[(size_t(y) * w + x) * 3];
            p[0] = uint8_t(x * 7);
            p[1] = uint8_t(y * 12);
            p[2] = uint8_t((x + y) * 5);
        }
    std::vector<uint8_t> jpeg;
    REQUIRE(stbi_write_jpg_to_func(append_bytes, &jpeg, w, h, 3, px.data(), 90));
    const exot::Image want = exot::decode_image(jpeg.data(), jpeg.size(), "original");

    // With tables: returned unchanged.
    CHECK(exot::jpeg_with_default_huffman(jpeg.data(), jpeg.size()) == jpeg);

    const std::vector<uint8_t> bare = strip_huffman_tables(jpeg);
    REQUIRE(bare.size() < jpeg.size());
    // (stb_image has no implied tables: decoding `bare` reads whatever its table memory holds.)
    auto has_dht = [](const std::vector<uint8_t>& j) {
        for (size_t i = 0; i + 1 < j.size(); ++i)
            if (j[i] == 0xff && j[i + 1] == 0xc4) return true;
        return false;
    };
    CHECK_FALSE(has_dht(bare));
    const std::vector<uint8_t> fixed = exot::jpeg_with_default_huffman(bare.data(), bare.size());
    CHECK(has_dht(fixed));
    CHECK(fixed.size() == bare.size() + 4 + 2 * (17 + 12) + 2 * (17 + 162));
    const exot::Image got = exot::decode_image(fixed.data(), fixed.size(), "fixed");
    REQUIRE(got.width == w);
    REQUIRE(got.height == h);
    CHECK(got.rgb == want.rgb);

    // Not a JPEG, or truncated: passed through for the decoder to report.
    const std::vector<uint8_t> junk = {1, 2, 3, 4, 5};
    CHECK(exot::jpeg_with_default_huffman(junk.data(), junk.size()) == junk);
    const std::vector<uint8_t> cut(bare.begin(), bare.begin() + 6);
    CHECK(exot::jpeg_with_default_huffman(cut.data(), cut.size()) == cut);
}
