// Shared helpers for the tests: where the fixtures and generated test data live, and
// reading the fixtures' raw float32 tensors.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "tracker/core/box.h"
#include "tracker/model/exot_network.h"
#include "tracker/core/image.h"

namespace exot_test {

// $EXOT_FIXTURES, else <source>/../shared/fixtures; "" when neither exists.
std::string fixtures_dir();
// EXOT_REQUIRE_FIXTURES=1 (set by CI): a missing fixture is a failure, not a skip.
bool fixtures_required();
// <build>/testdata: generated checkpoints and outputs (never written into the fixtures).
std::string testdata_dir();
// The converted seed-1 checkpoint written by the make_seed1_weights test.
std::string seed1_weights();
// The exot binary under test ($EXOT_BIN).
std::string exot_bin();

// Restores the best ISA and one thread when a kernel test that lowered them ends.
struct IsaGuard {
    ~IsaGuard();
};
// n uniform values in [lo, hi) from a fixed seed.
std::vector<float> random_vec(size_t n, uint32_t seed, float lo = -1.f, float hi = 1.f);

// The tiny seeded model the make_tiny_weights test writes (testdata/tiny.exot), loaded once.
std::shared_ptr<const exot::ExotWeights> tiny_weights();
// data/demo_clip/frame_NNNN.png and the clip's initial box (its init.txt).
exot::Image demo_clip_frame(int i);
constexpr exot::Box kDemoClipInit{32, 102, 56, 56};

std::vector<float> read_f32(const std::string& path);
std::vector<uint8_t> read_bytes(const std::string& path);
void write_bytes(const std::string& path, const std::vector<uint8_t>& data);
bool file_exists(const std::string& path);

// max |a - b| and max |b|, for "error relative to the reference's scale" checks.
double max_abs_diff(const float* a, const float* b, size_t n);
double max_abs(const float* a, size_t n);

// Runs a shell command, returns its exit status and (merged) output.
int run(const std::string& cmd, std::string* output);

}  // namespace exot_test
