// Frame decoding (stb_image), caller pixel buffers, and frame folders.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "tests/support/stb_write.h"
#include "tests/support/test_support.h"
#include "tracker/io/frame_folder.h"
#include "tracker/io/image_codec.h"

using namespace exot;
using exot_test::error_of;
namespace fs = std::filesystem;

namespace {

// A fresh folder under the build tree's testdata.
std::string scratch_dir(const std::string& name) {
    const fs::path p = fs::path(exot_test::testdata_dir()) / ("image_io_" + name);
    fs::remove_all(p);
    fs::create_directories(p);
    return p.string();
}

void write_file(const std::string& path, const std::string& content) {
    std::ofstream f(path, std::ios::binary);
    f << content;
}

std::vector<uint8_t> random_pixels(size_t n, uint32_t seed) {
    std::mt19937 rng(seed);
    std::vector<uint8_t> v(n);
    for (auto& b : v) b = static_cast<uint8_t>(rng() & 0xff);
    return v;
}

}  // namespace

TEST_CASE("load_image decodes PNG RGB, grayscale and RGBA to RGB") {
    const std::string dir = scratch_dir("png");
    const int w = 13, h = 7;
    const auto rgb = random_pixels(static_cast<size_t>(w) * h * 3, 1);
    const auto gray = random_pixels(static_cast<size_t>(w) * h, 2);
    const auto rgba = random_pixels(static_cast<size_t>(w) * h * 4, 3);
    REQUIRE(stbi_write_png((dir + "/rgb.png").c_str(), w, h, 3, rgb.data(), w * 3));
    REQUIRE(stbi_write_png((dir + "/gray.png").c_str(), w, h, 1, gray.data(), w));
    REQUIRE(stbi_write_png((dir + "/rgba.png").c_str(), w, h, 4, rgba.data(), w * 4));

    const Image a = load_image(dir + "/rgb.png");
    CHECK(a.width == w);
    CHECK(a.height == h);
    CHECK(a.rgb == rgb);

    const Image g = load_image(dir + "/gray.png");
    REQUIRE(g.rgb.size() == rgb.size());
    bool gray_ok = true;
    for (size_t i = 0; i < gray.size(); ++i)
        gray_ok &= g.rgb[3 * i] == gray[i] && g.rgb[3 * i + 1] == gray[i] && g.rgb[3 * i + 2] == gray[i];
    CHECK(gray_ok);

    const Image c = load_image(dir + "/rgba.png");
    REQUIRE(c.rgb.size() == rgb.size());
    bool alpha_dropped = true;
    for (size_t i = 0; i < gray.size(); ++i)
        for (int k = 0; k < 3; ++k) alpha_dropped &= c.rgb[3 * i + k] == rgba[4 * i + k];
    CHECK(alpha_dropped);
}

TEST_CASE("load_image decodes JPEG and in-memory buffers") {
    const std::string dir = scratch_dir("jpeg");
    const int w = 32, h = 16;
    std::vector<uint8_t> smooth(static_cast<size_t>(w) * h * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int k = 0; k < 3; ++k) smooth[(static_cast<size_t>(y) * w + x) * 3 + k] = static_cast<uint8_t>(40 + 4 * x + 2 * y + 30 * k);
    REQUIRE(stbi_write_jpg((dir + "/f.JPG").c_str(), w, h, 3, smooth.data(), 95));
    const Image j = load_image(dir + "/f.JPG");
    REQUIRE(j.rgb.size() == smooth.size());
    int max_err = 0;
    for (size_t i = 0; i < smooth.size(); ++i) max_err = std::max(max_err, std::abs(int(j.rgb[i]) - int(smooth[i])));
    CHECK(max_err < 12);  // lossy, but the right picture

    std::ifstream f(dir + "/f.JPG", std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    const Image m = decode_image(bytes.data(), bytes.size(), "camera frame");
    CHECK(m.rgb == j.rgb);
    const std::string e = error_of([&] { decode_image(bytes.data(), 10, "camera frame"); });
    CHECK(e.rfind("camera frame: ", 0) == 0);
    CHECK(!error_of([&] { decode_image(nullptr, 0, "x"); }).empty());
}

TEST_CASE("load_image reports missing, empty and broken files with the path") {
    const std::string dir = scratch_dir("bad");
    const std::string missing = dir + "/nope.png";
    std::string e = error_of([&] { load_image(missing); });
    CHECK(e.rfind(missing + ": ", 0) == 0);
    CHECK(e.find("not found") != std::string::npos);

    write_file(dir + "/empty.png", "");
    e = error_of([&] { load_image(dir + "/empty.png"); });
    CHECK(e.rfind(dir + "/empty.png: ", 0) == 0);
    CHECK(e.find("empty") != std::string::npos);

    write_file(dir + "/junk.png", "this is not an image at all");
    e = error_of([&] { load_image(dir + "/junk.png"); });
    CHECK(e.rfind(dir + "/junk.png: ", 0) == 0);

    // A truncated PNG.
    const auto px = random_pixels(64 * 64 * 3, 4);
    REQUIRE(stbi_write_png((dir + "/full.png").c_str(), 64, 64, 3, px.data(), 64 * 3));
    std::ifstream f(dir + "/full.png", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    write_file(dir + "/cut.png", bytes.substr(0, bytes.size() / 2));
    CHECK(!error_of([&] { load_image(dir + "/cut.png"); }).empty());

    CHECK(error_of([&] { load_image(dir); }).find("not a regular file") != std::string::npos);
}

TEST_CASE("image_from_pixels converts every format and honours the stride") {
    const int w = 5, h = 3;
    struct Case { PixelFormat fmt; int bpp; };
    for (const Case c : {Case{PixelFormat::RGB8, 3}, Case{PixelFormat::BGR8, 3}, Case{PixelFormat::RGBA8, 4},
                         Case{PixelFormat::BGRA8, 4}, Case{PixelFormat::GRAY8, 1}}) {
        CHECK(bytes_per_pixel(c.fmt) == c.bpp);
        const size_t stride = static_cast<size_t>(w) * c.bpp + 3;  // padded rows
        const auto buf = random_pixels(stride * h, 9);
        const Image im = image_from_pixels(buf.data(), w, h, stride, c.fmt);
        REQUIRE(im.width == w);
        REQUIRE(im.height == h);
        REQUIRE(im.rgb.size() == static_cast<size_t>(w) * h * 3);
        bool ok = true;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const uint8_t* s = buf.data() + y * stride + static_cast<size_t>(x) * c.bpp;
                const uint8_t* d = im.rgb.data() + (static_cast<size_t>(y) * w + x) * 3;
                uint8_t r = s[0], g = s[1 % c.bpp], b = s[2 % c.bpp];
                if (c.fmt == PixelFormat::BGR8 || c.fmt == PixelFormat::BGRA8) std::swap(r, b);
                if (c.fmt == PixelFormat::GRAY8) r = g = b = s[0];
                ok &= d[0] == r && d[1] == g && d[2] == b;
            }
        CHECK(ok);
    }
    const uint8_t px[12] = {};
    CHECK_THROWS_AS(image_from_pixels(nullptr, 2, 2, 6, PixelFormat::RGB8), std::invalid_argument);
    CHECK_THROWS_AS(image_from_pixels(px, 0, 2, 6, PixelFormat::RGB8), std::invalid_argument);
    CHECK_THROWS_AS(image_from_pixels(px, 2, -1, 6, PixelFormat::RGB8), std::invalid_argument);
    CHECK_THROWS_AS(image_from_pixels(px, 2, 2, 5, PixelFormat::RGB8), std::invalid_argument);
    CHECK_THROWS_AS(image_from_pixels(px, 2, 2, 7, PixelFormat::RGBA8), std::invalid_argument);
    CHECK_NOTHROW(image_from_pixels(px, 2, 2, 2, PixelFormat::GRAY8));
}

TEST_CASE("list_frames: PNG/JPEG files in name order, nothing else") {
    const std::string dir = scratch_dir("frames");
    for (const char* n : {"frame_0010.png", "frame_0002.PNG", "frame_0001.jpg", "frame_0003.JpEg", "notes.txt",
                          "frame_0004.png.bak", "frame_0005.gif", "png", ".jpg"})
        write_file(dir + "/" + n, "x");
    fs::create_directories(dir + "/sub.png");
    write_file(dir + "/sub.png/frame_0000.png", "x");
    const auto frames = list_frames(dir);
    const std::vector<std::string> expect = {dir + "/.jpg", dir + "/frame_0001.jpg", dir + "/frame_0002.PNG",
                                             dir + "/frame_0003.JpEg", dir + "/frame_0010.png"};
    CHECK(frames == expect);
    CHECK(list_frames(dir + "/") == expect);

    CHECK(is_frame_file_name("a.jpeg"));
    CHECK(!is_frame_file_name("a.jpe"));
    CHECK(!is_frame_file_name("jpg"));

    std::string e = error_of([&] { list_frames(dir + "/missing"); });
    CHECK(e.find("not found") != std::string::npos);
    e = error_of([&] { list_frames(dir + "/notes.txt"); });
    CHECK(e.find("not a folder") != std::string::npos);
    const std::string empty = scratch_dir("no_frames");
    write_file(empty + "/readme.md", "x");
    e = error_of([&] { list_frames(empty); });
    CHECK(e.find("no PNG or JPEG") != std::string::npos);
}

TEST_CASE("the fixture clip lists and decodes as 32 RGB frames") {
    const std::string fx = exot_test::fixtures_dir();
    if (fx.empty()) return;
    const auto frames = list_frames(fx + "/clip_a");
    REQUIRE(frames.size() == 32);
    CHECK(fs::path(frames.front()).filename() == "frame_0000.png");
    CHECK(fs::path(frames.back()).filename() == "frame_0031.png");
    const Image im = load_image(frames[5]);
    CHECK(im.width == 320);
    CHECK(im.height == 240);
}

namespace {

// A PNG signature and IHDR claiming w x h RGB pixels, then `total` bytes in all (sparse).
std::string png_header_file(const std::string& path, uint32_t w, uint32_t h, uintmax_t total) {
    std::string b = "\x89PNG\r\n\x1a\n";
    auto be32 = [&](uint32_t v) {
        for (int s = 24; s >= 0; s -= 8) b += static_cast<char>((v >> s) & 0xff);
    };
    be32(13);
    b += "IHDR";
    be32(w);
    be32(h);
    b += std::string("\x08\x02\x00\x00\x00", 5);
    be32(0);  // CRC: stb does not check it
    std::ofstream(path, std::ios::binary) << b;
    fs::resize_file(path, total);
    return path;
}

long peak_rss_kib() {
    std::ifstream f("/proc/self/status");
    for (std::string l; std::getline(f, l);)
        if (l.rfind("VmHWM:", 0) == 0) return std::stol(l.substr(6));
    return -1;
}

}  // namespace

TEST_CASE("an image file's header is checked before the file is read: a huge file claiming gigapixels costs nothing") {
    const std::string dir = scratch_dir("huge");
    // 200 MB on disk (sparse), a header claiming 10^10 pixels: refused from its first bytes.
    const std::string bomb = png_header_file(dir + "/bomb.png", 100000, 100000, uintmax_t(200) << 20);
    const long before = peak_rss_kib();
    REQUIRE(before > 0);
    const std::string m = error_of<std::runtime_error>([&] { load_image(bomb); });
    CHECK(m == bomb + ": image is 100000x100000, more than the 67108864 pixels a frame may have");
    CHECK(peak_rss_kib() - before < 32 * 1024);  // reading it whole would add 200 MB
    // Larger than any image within the limit can be: refused from its size alone.
    const std::string big = png_header_file(dir + "/big.png", 64, 64, uintmax_t(300) << 20);
    CHECK(error_of<std::runtime_error>([&] { load_image(big); }).find("more than the 256 MiB") != std::string::npos);
    CHECK(peak_rss_kib() - before < 32 * 1024);
}

TEST_CASE("a caller's buffer of more than 2^26 pixels is refused before anything is allocated") {
    const uint8_t px[4] = {};
    CHECK_THROWS_WITH_AS(image_from_pixels(px, 8193, 8192, 8193 * 3, PixelFormat::RGB8),
                         doctest::Contains("more than the 67108864 pixels a frame may have"), std::invalid_argument);
    CHECK_THROWS_AS(image_from_pixels(px, 1 << 30, 1 << 30, size_t(3) << 30, PixelFormat::RGB8), std::invalid_argument);
    CHECK_THROWS_AS(image_from_pixels(px, 4, 4, SIZE_MAX / 2, PixelFormat::RGB8), std::invalid_argument);
    CHECK(frame_size_ok(8192, 8192));
    CHECK_FALSE(frame_size_ok(8192, 8193));
    CHECK_FALSE(frame_size_ok(0, 5));
}
