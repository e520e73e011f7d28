// Shared helpers for the tests: where the fixtures and generated test data live, the demo clip
// and the tiny model, reading and writing whole files, small comparisons. The other files here
// hold one concept each: kernel_checks.h (ISAs, seeded inputs, error measures), cli_runner.h
// (running the binary), scratch_dir.h, stb_write.h, weights_bytes.h (.exot bytes), clip_a.h
// (the fixtures' sequence), synthetic_frames.h, synthetic_sequence.h (TREK-150 folders), position_encoding_reference.h.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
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

// The tiny seeded model the make_tiny_weights test writes: its path (testdata/tiny.exot), and
// the model loaded once.
std::string tiny_weights_path();
std::shared_ptr<const exot::ExotWeights> tiny_weights();
// data/demo_clip, its frame_NNNN.png and the clip's initial box (its init.txt).
std::string demo_clip_dir();
exot::Image demo_clip_frame(int i);
constexpr exot::Box kDemoClipInit{32, 102, 56, 56};

std::vector<float> read_f32(const std::string& path);
std::vector<uint8_t> read_bytes(const std::string& path);
void write_bytes(const std::string& path, const std::vector<uint8_t>& data);
// The whole file as bytes in a string; "" when it cannot be opened (tests then compare and fail).
std::string read_text(const std::string& path);
// Writes `text` to path (replacing it); REQUIREs that it was written.
void write_text(const std::string& path, const std::string& text);
bool file_exists(const std::string& path);

// `part` occurs in `s` (error messages, command output).
bool contains(const std::string& s, const std::string& part);
// The message of the E that f() throws; "" when it throws none.
template <typename E = std::runtime_error, typename F>
std::string error_of(F&& f) {
    try {
        f();
    } catch (const E& e) {
        return e.what();
    }
    return "";
}
// All four coordinates equal, exactly.
bool same_box(const exot::Box& a, const exot::Box& b);

}  // namespace exot_test
