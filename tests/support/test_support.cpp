#include "tests/support/test_support.h"

#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include <doctest/doctest.h>

#include "tracker/io/image_codec.h"

namespace exot_test {

bool file_exists(const std::string& path) {
    struct stat st;
    return ::stat(path.c_str(), &st) == 0;
}

std::string fixtures_dir() {
    const char* e = std::getenv("EXOT_FIXTURES");
    std::string d = (e && *e) ? e : std::string(EXOT_SOURCE_DIR) + "/../shared/fixtures";
    return file_exists(d + "/exot_st50_params.tsv") ? d : "";
}

bool fixtures_required() {
    const char* e = std::getenv("EXOT_REQUIRE_FIXTURES");
    return e && std::string(e) == "1";
}

std::string testdata_dir() { return EXOT_TESTDATA_DIR; }
std::string seed1_weights() { return testdata_dir() + "/seed1.exot"; }

std::vector<uint8_t> read_bytes(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw std::runtime_error("cannot open " + path);
    return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& data) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
    if (!f) throw std::runtime_error("cannot write " + path);
}

std::string read_text(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

void write_text(const std::string& path, const std::string& text) {
    std::ofstream f(path, std::ios::trunc);
    f << text;
    REQUIRE(f.good());
}

std::vector<float> read_f32(const std::string& path) {
    std::vector<uint8_t> b = read_bytes(path);
    if (b.size() % 4) throw std::runtime_error(path + ": size is not a multiple of 4");
    std::vector<float> v(b.size() / 4);
    std::memcpy(v.data(), b.data(), b.size());
    return v;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

bool same_box(const exot::Box& a, const exot::Box& b) { return a.x == b.x && a.y == b.y && a.w == b.w && a.h == b.h; }

std::string tiny_weights_path() { return testdata_dir() + "/tiny.exot"; }

std::shared_ptr<const exot::ExotWeights> tiny_weights() {
    static const std::shared_ptr<const exot::ExotWeights> w = exot::ExotWeights::load(tiny_weights_path());
    return w;
}

std::string demo_clip_dir() { return std::string(EXOT_SOURCE_DIR) + "/data/demo_clip"; }

exot::Image demo_clip_frame(int i) {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%04d.png", i);
    return exot::load_image(demo_clip_dir() + name);
}

}  // namespace exot_test
