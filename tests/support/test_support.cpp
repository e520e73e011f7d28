#include "tests/support/test_support.h"

#include <random>

#include "engine/cpu_features.h"
#include "engine/thread_pool.h"
#include "tracker/io/image_codec.h"

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sys/wait.h>
#include <fstream>
#include <stdexcept>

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

std::string exot_bin() {
    const char* e = std::getenv("EXOT_BIN");
    return (e && *e) ? e : std::string(EXOT_BINARY_DIR) + "/exot";
}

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

std::vector<float> read_f32(const std::string& path) {
    std::vector<uint8_t> b = read_bytes(path);
    if (b.size() % 4) throw std::runtime_error(path + ": size is not a multiple of 4");
    std::vector<float> v(b.size() / 4);
    std::memcpy(v.data(), b.data(), b.size());
    return v;
}

double max_abs_diff(const float* a, const float* b, size_t n) {
    double m = 0;
    for (size_t i = 0; i < n; ++i) {
        const double d = std::fabs(static_cast<double>(a[i]) - b[i]);
        if (!(d <= m)) m = d;  // NaN propagates as the worst case
    }
    return m;
}

double max_abs(const float* a, size_t n) {
    double m = 0;
    for (size_t i = 0; i < n; ++i) m = std::fmax(m, std::fabs(static_cast<double>(a[i])));
    return m;
}

int run(const std::string& cmd, std::string* output) {
    std::string full = cmd + " 2>&1";
    FILE* p = ::popen(full.c_str(), "r");
    if (!p) return -1;
    char buf[4096];
    std::string out;
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    int st = ::pclose(p);
    if (output) *output = out;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::shared_ptr<const exot::ExotWeights> tiny_weights() {
    static const std::shared_ptr<const exot::ExotWeights> w = exot::ExotWeights::load(testdata_dir() + "/tiny.exot");
    return w;
}

exot::Image demo_clip_frame(int i) {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%04d.png", i);
    return exot::load_image(std::string(EXOT_SOURCE_DIR) + "/data/demo_clip" + name);
}

IsaGuard::~IsaGuard() {
    exot::set_isa_limit(exot::best_supported_isa());
    exot::set_num_threads(1);
}

std::vector<float> random_vec(size_t n, uint32_t seed, float lo, float hi) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(lo, hi);
    std::vector<float> v(n);
    for (auto& x : v) x = u(rng);
    return v;
}

}  // namespace exot_test
