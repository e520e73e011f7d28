// The weights reader accepts a good file and rejects each kind of corruption with its own
// message, never reading out of bounds. Works on testdata/tiny.exot (make_tiny_weights).
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include <sys/stat.h>
#include <unistd.h>

#include "tests/support/test_support.h"
#include "tests/support/weights_bytes.h"
#include "tracker/model/model_config.h"
#include "tracker/model/param_spec.h"
#include "weights_format/weights_file.h"

using namespace exot;
using exot_test::read_bytes;
using exot_test::tiny_weights_path;
using exot_test::write_bytes;
using namespace exot_test::weights_bytes;

namespace {

// Loads the mutated bytes and returns the error message ("" if accepted, config and shapes included).
std::string load_error(const std::vector<uint8_t>& bytes) {
    const std::string path = exot_test::testdata_dir() + "/corrupt.exot";
    write_bytes(path, bytes);
    try {
        WeightsFile f(path);
        check_params(f, parse_exot_config(f.config()));
    } catch (const WeightsError& e) {
        const std::string m = e.what();
        CHECK(m.rfind(path + ": ", 0) == 0);          // names the file
        CHECK(m.find('\n') == std::string::npos);     // one line
        return m;
    }
    return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("a good file loads and every tensor is where the table says") {
    WeightsFile f(tiny_weights_path());
    const ExotConfig cfg = parse_exot_config(f.config());
    check_params(f, cfg);
    CHECK(cfg.hidden_dim == 32);
    CHECK(cfg.num_heads == 4);
    CHECK(f.tensors().size() == expected_params(cfg).size());
    for (const TensorInfo& t : f.tensors()) {
        CHECK(reinterpret_cast<uintptr_t>(t.data) % 64 == 0);
        CHECK(crc32(t.data, t.nbytes) == t.crc32);
    }
}

TEST_CASE("missing and empty files") {
    CHECK_THROWS_WITH_AS(WeightsFile("/nonexistent/x.exot"), doctest::Contains("cannot open"), WeightsError);
    CHECK(contains(load_error({}), "empty"));
}

TEST_CASE("truncated at any point") {
    const std::vector<uint8_t> good = read_bytes(tiny_weights_path());
    for (size_t cut : {size_t(1), size_t(64), size_t(127), size_t(128), size_t(300), table_off(good) + 5,
                       data_off(good), data_off(good) + 1000, good.size() / 2, good.size() - 1}) {
        std::vector<uint8_t> b(good.begin(), good.begin() + static_cast<long>(cut));
        const std::string m = load_error(b);
        INFO("cut at " << cut << ": " << m);
        CHECK(contains(m, "truncated"));
    }
}

TEST_CASE("bad magic and version") {
    std::vector<uint8_t> b = read_bytes(tiny_weights_path());
    b[0] = 'X';
    CHECK(contains(load_error(b), "bad magic"));
    b = read_bytes(tiny_weights_path());
    put<uint32_t>(b, 8, 7);
    CHECK(contains(load_error(b), "unsupported version 7"));
}

TEST_CASE("sections and offsets past the end") {
    std::vector<uint8_t> b = read_bytes(tiny_weights_path());
    put<uint64_t>(b, 32, uint64_t(1) << 62);  // config size overflowing
    CHECK(contains(load_error(b), "config section"));
    b = read_bytes(tiny_weights_path());
    put<uint64_t>(b, 48, 1000000);  // tensor count
    CHECK(contains(load_error(b), "implausible tensor count"));
    b = read_bytes(tiny_weights_path());
    put<uint64_t>(b, entry(b, 3) + 104, get<uint64_t>(b, 64));  // tensor offset = data size
    fix_table_crc(b);
    CHECK(contains(load_error(b), "past the end of the data section"));
    b = read_bytes(tiny_weights_path());
    put<uint64_t>(b, entry(b, 3) + 104, ~uint64_t(0) - 63);  // huge, aligned offset: overflow-safe
    fix_table_crc(b);
    CHECK(contains(load_error(b), "past the end"));
}

TEST_CASE("table edits are caught by the table checksum") {
    std::vector<uint8_t> b = read_bytes(tiny_weights_path());
    b[entry(b, 2) + 90] ^= 1;  // a dimension, without fixing the checksum
    CHECK(contains(load_error(b), "table checksum mismatch"));
}

TEST_CASE("wrong shape for the config") {
    std::vector<uint8_t> b = read_bytes(tiny_weights_path());
    // bottleneck.bias [32] -> [2,16]: same bytes, consistent table, but not what the config implies.
    const WeightsFile f(tiny_weights_path());
    size_t idx = 0;
    while (f.tensors()[idx].name != "bottleneck.bias") ++idx;
    put<uint32_t>(b, entry(b, idx) + 84, 2);
    put<uint32_t>(b, entry(b, idx) + 88, 2);
    put<uint32_t>(b, entry(b, idx) + 92, 16);
    fix_table_crc(b);
    const std::string m = load_error(b);
    CHECK(contains(m, "tensor 'bottleneck.bias' has shape [2,16], the config implies [32]"));
    // nbytes inconsistent with the shape
    b = read_bytes(tiny_weights_path());
    put<uint64_t>(b, entry(b, idx) + 112, 4);
    fix_table_crc(b);
    CHECK(contains(load_error(b), "does not match shape"));
}

TEST_CASE("flipped data byte is caught by the tensor checksum") {
    std::vector<uint8_t> b = read_bytes(tiny_weights_path());
    const size_t off = data_off(b) + get<uint64_t>(b, entry(b, 5) + 104) + 3;
    b[off] ^= 0x10;
    CHECK(contains(load_error(b), "checksum mismatch (corrupt data)"));
}

TEST_CASE("NaN and Inf weights") {
    for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
        std::vector<uint8_t> b = read_bytes(tiny_weights_path());
        const size_t e = entry(b, 0);  // conv1.weight, float32
        const size_t off = data_off(b) + get<uint64_t>(b, e + 104);
        put<float>(b, off + 4 * 10, bad);
        put<uint32_t>(b, e + 120, crc32(b.data() + off, get<uint64_t>(b, e + 112)));
        fix_table_crc(b);
        const std::string m = load_error(b);
        CHECK(contains(m, std::isnan(bad) ? "non-finite value NaN at element 10" : "non-finite value Inf"));
    }
}

TEST_CASE("config errors") {
    std::vector<uint8_t> b = read_bytes(tiny_weights_path());
    const size_t cfg_off = get<uint64_t>(b, 24), cfg_size = get<uint64_t>(b, 32);
    std::string text(reinterpret_cast<const char*>(b.data() + cfg_off), cfg_size);
    const size_t p = text.find("num_heads = 4");
    REQUIRE(p != std::string::npos);
    text.replace(p, 13, "num_heads = 5");  // same length: 32 % 5 != 0
    std::memcpy(b.data() + cfg_off, text.data(), cfg_size);
    put<uint32_t>(b, 72, crc32(b.data() + cfg_off, cfg_size));
    CHECK(contains(load_error(b), "config key 'num_heads' does not divide hidden_dim"));
    b[cfg_off + 3] ^= 0x20;  // without fixing the checksum
    CHECK(contains(load_error(b), "config checksum mismatch"));
}

TEST_CASE("a buffer in memory reads like the file") {
    const std::vector<uint8_t> b = read_bytes(tiny_weights_path());
    const WeightsFile mapped(tiny_weights_path());
    const WeightsFile copy(b.data(), b.size(), "in-memory");
    REQUIRE(copy.tensors().size() == mapped.tensors().size());
    for (size_t i = 0; i < copy.tensors().size(); ++i) {
        const TensorInfo &a = copy.tensors()[i], &m = mapped.tensors()[i];
        CHECK(a.name == m.name);
        CHECK(reinterpret_cast<uintptr_t>(a.data) % 64 == 0);
        CHECK(std::memcmp(a.data, m.data, a.nbytes) == 0);
    }
    CHECK(copy.config().items() == mapped.config().items());
    // The copy is private: the caller's buffer may go away.
    std::vector<uint8_t> tmp = b;
    const WeightsFile own(tmp.data(), tmp.size(), "temporary");
    tmp.assign(tmp.size(), 0);
    CHECK(crc32(own.tensors()[0].data, own.tensors()[0].nbytes) == own.tensors()[0].crc32);
    CHECK_THROWS_WITH_AS(WeightsFile(b.data(), 0, "nothing"), "nothing: file is empty", WeightsError);
    CHECK_THROWS_WITH_AS(WeightsFile(b.data(), 100, "short"), doctest::Contains("short: truncated"), WeightsError);
}

TEST_CASE("names and config text with control characters keep messages on one line") {
    std::vector<uint8_t> b = read_bytes(tiny_weights_path());
    b[entry(b, 2) + 3] = '\n';  // a tensor name with a line break
    fix_table_crc(b);
    CHECK(contains(load_error(b), "tensor #2: name has a control character"));

    b = read_bytes(tiny_weights_path());
    const size_t cfg_off = get<uint64_t>(b, 24), cfg_size = get<uint64_t>(b, 32);
    std::string text(reinterpret_cast<const char*>(b.data() + cfg_off), cfg_size);
    const size_t p = text.find("num_heads = 4");
    REQUIRE(p != std::string::npos);
    text[p + 12] = '\x1b';  // "num_heads = <ESC>": not an integer, and a terminal escape
    std::memcpy(b.data() + cfg_off, text.data(), cfg_size);
    put<uint32_t>(b, 72, crc32(b.data() + cfg_off, cfg_size));
    const std::string m = load_error(b);
    CHECK(contains(m, "config key 'num_heads' is not an integer: '\\x1b'"));
    CHECK(m.find('\x1b') == std::string::npos);
}

TEST_CASE("reserved and padding fields that FORMAT.md says are zero are refused when set") {
    const std::vector<uint8_t> good = read_bytes(tiny_weights_path());
    CHECK(load_error(good).empty());
    std::vector<uint8_t> b = good;
    b[80] = 1;  // first reserved header byte
    CHECK(contains(load_error(b), "reserved header byte 80 is not zero"));
    b = good;
    b[127] = 0xff;  // last reserved header byte
    CHECK(contains(load_error(b), "reserved header byte 127 is not zero"));
    b = good;
    put<uint32_t>(b, entry(b, 1) + 124, 7);  // an entry's reserved u32
    fix_table_crc(b);
    CHECK(contains(load_error(b), "reserved field is not zero"));
    b = good;
    const size_t name_len = std::strlen(reinterpret_cast<const char*>(b.data() + entry(b, 0)));
    REQUIRE(name_len + 2 < 80);
    b[entry(b, 0) + name_len + 1] = 'x';  // a byte after the name's NUL
    fix_table_crc(b);
    CHECK(contains(load_error(b), "tensor #0: name padding is not zero"));
}

TEST_CASE("after loading nothing depends on the file: rewriting or truncating it changes nothing") {
    const std::vector<uint8_t> good = read_bytes(tiny_weights_path());
    const std::string path = exot_test::testdata_dir() + "/replaced_under_reader.exot";
    write_bytes(path, good);
    const WeightsFile f(path);
    std::vector<std::vector<uint8_t>> before;
    for (const TensorInfo& t : f.tensors())
        before.emplace_back(static_cast<const uint8_t*>(t.data), static_cast<const uint8_t*>(t.data) + t.nbytes);
    // In place: every byte rewritten (what `cp new.exot model.exot` or an editor does) ...
    write_bytes(path, std::vector<uint8_t>(good.size(), 0xAB));
    for (size_t i = 0; i < f.tensors().size(); ++i)
        CHECK(std::memcmp(f.tensors()[i].data, before[i].data(), before[i].size()) == 0);
    // ... then cut to nothing: a mapping would raise SIGBUS on the next read.
    write_bytes(path, {});
    for (size_t i = 0; i < f.tensors().size(); ++i) {
        const TensorInfo& t = f.tensors()[i];
        CHECK(std::memcmp(t.data, before[i].data(), before[i].size()) == 0);
        CHECK(crc32(t.data, t.nbytes) == t.crc32);
    }
    ::unlink(path.c_str());
}

TEST_CASE("a FIFO with no writer is refused at once, not waited on") {
    const std::string fifo = exot_test::testdata_dir() + "/weights_fifo";
    ::unlink(fifo.c_str());
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    CHECK_THROWS_WITH_AS(WeightsFile{fifo}, doctest::Contains("not a regular file"), WeightsError);
    ::unlink(fifo.c_str());
}
