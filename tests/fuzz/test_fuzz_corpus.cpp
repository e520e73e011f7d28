// The fuzzers' seed corpora as regression tests: every file in tests/fuzz/corpus_weights and
// tests/fuzz/corpus_images goes through the same entry points as the libFuzzer targets
// (tools/run_fuzzers.sh), here without the fuzzer, so an input that once crashed -- saved
// into a corpus -- stays covered by the ordinary and the sanitizer test runs.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "tests/support/test_support.h"
#include "tracker/io/image_codec.h"
#include "tracker/io/jpeg_check.h"
#include "weights_format/weights_file.h"

// The harnesses themselves, each under its own name.
#define LLVMFuzzerTestOneInput fuzz_weights_reader_one
#include "tests/fuzz/fuzz_weights_reader.cpp"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fuzz_image_decode_one
#include "tests/fuzz/fuzz_image_decode.cpp"
#undef LLVMFuzzerTestOneInput

namespace fs = std::filesystem;

namespace {

std::vector<std::string> corpus(const std::string& name) {
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(std::string(EXOT_SOURCE_DIR) + "/tests/fuzz/" + name))
        if (e.is_regular_file()) files.push_back(e.path().string());
    return files;
}

}  // namespace

TEST_CASE("weights corpus: every file is handled, the valid one loads and tracks") {
    const std::vector<std::string> files = corpus("corpus_weights");
    REQUIRE(files.size() >= 3);
    int valid = 0;
    for (const std::string& f : files) {
        INFO(f);
        const std::vector<uint8_t> b = exot_test::read_bytes(f);
        fuzz_weights_reader_one(b.data(), b.size());
        try {
            exot::WeightsFile w(b.data(), b.size(), f);
            ++valid;
        } catch (const exot::WeightsError& e) {
            const std::string m = e.what();
            CHECK(m.rfind(f + ": ", 0) == 0);
            CHECK(m.find('\n') == std::string::npos);
        }
    }
    CHECK(valid >= 1);
}

TEST_CASE("image corpus: seeds decode to RGB images, crash_* inputs are refused") {
    const std::vector<std::string> files = corpus("corpus_images");
    REQUIRE(files.size() >= 8);
    for (const std::string& f : files) {
        INFO(f);
        const std::vector<uint8_t> b = exot_test::read_bytes(f);
        fuzz_image_decode_one(b.data(), b.size());
        if (fs::path(f).filename().string().rfind("crash_", 0) == 0) {
            // Inputs the fuzzer found crashing stb_image: now a one-line error.
            CHECK_THROWS_WITH_AS(exot::decode_image(b.data(), b.size(), f), doctest::Contains((f + ": cannot decode image").c_str()),
                                 std::runtime_error);
            continue;
        }
        const exot::Image im = exot::decode_image(b.data(), b.size(), f);
        CHECK(im.width == 16);
        CHECK(im.height == 12);
        // Every prefix is either a valid image or a one-line error, never a crash.
        for (size_t cut = 1; cut < b.size(); cut += 7) fuzz_image_decode_one(b.data(), cut);
    }
}

TEST_CASE("JPEG Huffman tables with more than 256 codes are refused before stb reads them") {
    // Found by fuzz_image_decode: stb_image 2.27 writes past its 257-entry size table.
    // The second one starts with FF fill bytes before the SOI marker, which stb accepts.
    for (const char* crash : {"crash_jpeg_dht_overflow.jpg", "crash_jpeg_dht_overflow_fill.jpg"}) {
        const std::vector<uint8_t> b =
            exot_test::read_bytes(std::string(EXOT_SOURCE_DIR) + "/tests/fuzz/corpus_images/" + crash);
        CHECK(exot::jpeg_huffman_table_overflows(b.data(), b.size()));
        CHECK_THROWS_WITH_AS(exot::decode_image(b.data(), b.size(), "x.jpg"),
                             "x.jpg: cannot decode image (corrupt JPEG: a Huffman table with more than 256 codes)",
                             std::runtime_error);
    }
    // Valid JPEGs pass, including progressive ones with tables between scans.
    for (const char* ok : {"baseline.jpg", "progressive.jpg", "gray.jpg"}) {
        const std::vector<uint8_t> j =
            exot_test::read_bytes(std::string(EXOT_SOURCE_DIR) + "/tests/fuzz/corpus_images/" + ok);
        CHECK_FALSE(exot::jpeg_huffman_table_overflows(j.data(), j.size()));
    }
    // 256 codes is the limit; one more overflows. A DHT of class 0, slot 0, 16 counts.
    std::vector<uint8_t> dht = {0xFF, 0xD8, 0xFF, 0xC4, 0x00, 0x00, 0x00};
    for (int k = 0; k < 16; ++k) dht.push_back(k == 7 ? 200 : (k == 8 ? 56 : 0));
    const size_t len = 2 + 17 + 256;
    dht[4] = uint8_t(len >> 8);
    dht[5] = uint8_t(len & 0xff);
    dht.resize(4 + len, 0);
    dht.push_back(0xFF);
    dht.push_back(0xD9);
    CHECK_FALSE(exot::jpeg_huffman_table_overflows(dht.data(), dht.size()));
    dht[7 + 8] = 57;  // 257 codes
    CHECK(exot::jpeg_huffman_table_overflows(dht.data(), dht.size()));
    // The same bytes inside an APP segment are not a table, and a DHT after the scan still counts.
    std::vector<uint8_t> app = {0xFF, 0xD8, 0xFF, 0xE1, 0x00, 0x14, 0xFF, 0xC4, 0x00, 0x13, 0x00};
    for (int k = 0; k < 15; ++k) app.push_back(0xFF);
    app[5] = uint8_t(app.size() - 4);
    const std::vector<uint8_t> end = {0xFF, 0xD9};
    std::vector<uint8_t> a = app;
    a.insert(a.end(), end.begin(), end.end());
    CHECK_FALSE(exot::jpeg_huffman_table_overflows(a.data(), a.size()));
    std::vector<uint8_t> scan = app;
    for (uint8_t x : {0xFF, 0xDA, 0x00, 0x02, 0x12, 0xFF, 0x00, 0x34, 0xFF, 0xD0, 0x56}) scan.push_back(x);
    scan.insert(scan.end(), dht.begin() + 2, dht.end());
    CHECK(exot::jpeg_huffman_table_overflows(scan.data(), scan.size()));
}
