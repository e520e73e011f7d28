// Bad input through the `exot` binary: every case must end in exactly one line on stderr that
// names the problem and exit code 1 (bad input, runtime error) or 2 (bad usage) -- never a
// signal. Weights are mutations of testdata/tiny.exot; frames are written here.
//
// Frames that change size mid-sequence are accepted, as upstream does: every frame is cropped
// around the previous box on its own, and clip_box keeps the box inside the current frame.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/cli_runner.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/stb_write.h"
#include "tests/support/test_support.h"
#include "tests/support/weights_bytes.h"
#include "tracker/io/image_codec.h"
#include "weights_format/weights_file.h"

namespace fs = std::filesystem;
using namespace exot_test;
using namespace exot_test::weights_bytes;

namespace {

const ScratchDir scratch("bad_inputs");

struct Outcome {
    int code = -1;        // exit code; -1 when killed by a signal
    std::string err;      // all of stderr
};

Outcome run_exot(const std::string& args) {
    fs::create_directories(scratch.path());
    const std::string err_path = scratch.path() + "/stderr.txt";
    const std::string cmd = quoted(exot_test::exot_bin()) + " " + args + " >/dev/null 2>" + quoted(err_path);
    const int st = std::system(cmd.c_str());
    Outcome o;
    // sh reports a child killed by signal N as exit status 128 + N.
    if (WIFEXITED(st) && WEXITSTATUS(st) < 128) o.code = WEXITSTATUS(st);
    const std::vector<uint8_t> e = read_bytes(err_path);
    o.err.assign(e.begin(), e.end());
    return o;
}

// Exit code `code`, and stderr is one line "exot CMD: ..." containing `part`.
Outcome expect_failure(const std::string& args, int code, const std::string& part) {
    const Outcome o = run_exot(args);
    INFO("exot " << args);
    INFO("stderr: " << o.err);
    CHECK(o.code == code);
    CHECK(o.err.rfind("exot", 0) == 0);  // "exot CMD: ..." or "exot: ..." 
    CHECK(o.err.size() > 1);
    CHECK(o.err.find('\n') == o.err.size() - 1);  // exactly one line
    CHECK(contains(o.err, part));
    return o;
}

std::string track_args(const std::string& weights, const std::string& frames, const std::string& init = "32,102,56,56") {
    return "track --weights " + quoted(weights) + " --frames " + quoted(frames) + " --init " + quoted(init) +
           " --threads 1 --quiet --out " + quoted(scratch.path() + "/results.tsv");
}

// --- weights mutations (FORMAT.md offsets) ------------------------------------------------
size_t find_tensor(const std::vector<uint8_t>& b, const std::string& name) {
    for (size_t i = 0; i < get<uint64_t>(b, 48); ++i)
        if (name == reinterpret_cast<const char*>(b.data() + entry(b, i))) return i;
    FAIL("no tensor " << name);
    return 0;
}

std::string write_weights(const std::string& name, const std::vector<uint8_t>& bytes) {
    fs::create_directories(scratch.path());
    const std::string p = scratch.path() + "/" + name;
    write_bytes(p, bytes);
    return p;
}

// The message names the file ("FILE: ...") and contains `part`.
void expect_bad_weights(const std::string& name, const std::vector<uint8_t>& bytes, const std::string& part) {
    const std::string p = write_weights(name, bytes);
    CHECK(contains(expect_failure(track_args(p, demo_clip_dir()), 1, part).err, p + ": "));
}

// --- frames --------------------------------------------------------------------------------
std::string frame_name(const std::string& dir, int i, const char* ext = "png") {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%04d.%s", i, ext);
    return dir + name;
}

void write_png(const std::string& path, int w, int h, int comp, const std::vector<uint8_t>& px) {
    REQUIRE(stbi_write_png(path.c_str(), w, h, comp, px.data(), w * comp) != 0);
}

// The first n demo frames copied as RGB PNGs.
std::string rgb_clip(const std::string& name, int n) {
    const std::string d = scratch.fresh(name);
    for (int i = 0; i < n; ++i) {
        const exot::Image im = demo_clip_frame(i);
        write_png(frame_name(d, i), im.width, im.height, 3, im.rgb);
    }
    return d;
}

void put_be32(std::vector<uint8_t>& out, uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) out.push_back(uint8_t(v >> s));
}

// A 16-bit grayscale PNG written by hand (stb_image_write writes 8-bit samples only).
void write_png16_gray(const std::string& path, int w, int h, const std::vector<uint16_t>& px) {
    std::vector<uint8_t> raw;  // per row: filter type 0, then big-endian samples
    for (int y = 0; y < h; ++y) {
        raw.push_back(0);
        for (int x = 0; x < w; ++x) {
            raw.push_back(uint8_t(px[size_t(y) * w + x] >> 8));
            raw.push_back(uint8_t(px[size_t(y) * w + x] & 0xff));
        }
    }
    int zlen = 0;
    unsigned char* z = stbi_zlib_compress(raw.data(), int(raw.size()), &zlen, 8);
    REQUIRE(z != nullptr);
    std::vector<uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    auto chunk = [&](const char* type, const std::vector<uint8_t>& data) {
        put_be32(out, uint32_t(data.size()));
        std::vector<uint8_t> td(type, type + 4);
        td.insert(td.end(), data.begin(), data.end());
        out.insert(out.end(), td.begin(), td.end());
        put_be32(out, exot::crc32(td.data(), td.size()));  // PNG uses the zlib CRC-32
    };
    std::vector<uint8_t> ihdr;
    put_be32(ihdr, uint32_t(w));
    put_be32(ihdr, uint32_t(h));
    for (uint8_t b : {16, 0, 0, 0, 0}) ihdr.push_back(b);  // depth 16, grayscale, no interlace
    chunk("IHDR", ihdr);
    chunk("IDAT", std::vector<uint8_t>(z, z + zlen));
    std::free(z);
    chunk("IEND", {});
    write_bytes(path, out);
}

// results.tsv rows as cells, without the header and the timing column (last).
std::vector<std::vector<std::string>> read_results(const std::string& path) {
    std::ifstream f(path);
    std::string line;
    std::getline(f, line);
    std::vector<std::vector<std::string>> rows;
    while (std::getline(f, line)) {
        std::vector<std::string> cells;
        std::istringstream ss(line);
        std::string c;
        while (std::getline(ss, c, '\t')) cells.push_back(c);
        if (!cells.empty()) cells.pop_back();
        rows.push_back(cells);
    }
    return rows;
}

std::vector<std::vector<std::string>> track_ok(const std::string& frames, const std::string& out_name) {
    const std::string out = scratch.path() + "/" + out_name;
    const Outcome o = run_exot("track --weights " + quoted(tiny_weights_path()) + " --frames " + quoted(frames) +
                           " --init 32,102,56,56 --threads 1 --quiet --out " + quoted(out));
    INFO("stderr: " << o.err);
    REQUIRE(o.code == 0);
    CHECK(o.err.empty());
    return read_results(out);
}

}  // namespace

TEST_CASE("weights: missing, empty, not a file") {
    REQUIRE(exot_test::file_exists(tiny_weights_path()));
    expect_failure(track_args(scratch.path() + "/none.exot", demo_clip_dir()), 1,
                   "none.exot: cannot open: No such file");
    expect_bad_weights("empty.exot", {}, "file is empty");
    fs::create_directories(scratch.path() + "/dir.exot");
    expect_failure(track_args(scratch.path() + "/dir.exot", demo_clip_dir()), 1, "dir.exot: not a regular file");
    expect_failure("info " + quoted(scratch.path() + "/none.exot"), 1, "cannot open");
}

TEST_CASE("weights: truncated at many points") {
    const std::vector<uint8_t> good = read_bytes(tiny_weights_path());
    // Through the binary at the section boundaries and a spread of points (each run starts a
    // process, so not at every byte) ...
    const std::vector<size_t> cuts = {1, 64, 127, 128, table_off(good) + 128 * 3 + 17, data_off(good),
                                      good.size() / 2, good.size() - 1};
    for (size_t cut : cuts) {
        std::vector<uint8_t> b(good.begin(), good.begin() + static_cast<long>(cut));
        expect_bad_weights("cut.exot", b, "truncated");
    }
    // ... and in-process at every header byte and every 61st byte after it.
    for (size_t cut = 0; cut < good.size(); cut += cut < 256 ? 1 : 61) {
        std::string msg;
        try {
            exot::WeightsFile f(good.data(), cut, "cut@" + std::to_string(cut));
        } catch (const exot::WeightsError& e) {
            msg = e.what();
        }
        INFO("cut at " << cut << ": " << msg);
        CHECK(msg.rfind("cut@" + std::to_string(cut) + ": ", 0) == 0);
        CHECK((contains(msg, "truncated") || (cut == 0 && contains(msg, "empty"))));
    }
    // A truncated file whose header was made to agree with its size: the sections it
    // announces now lie outside it.
    for (size_t cut : {table_off(good) + 64, data_off(good) + 100, good.size() - 200}) {
        std::vector<uint8_t> b(good.begin(), good.begin() + static_cast<long>(cut));
        put<uint64_t>(b, 16, cut);
        const std::string p = write_weights("cut_fixed.exot", b);
        const Outcome o = run_exot(track_args(p, demo_clip_dir()));
        INFO("cut " << cut << ": " << o.err);
        CHECK(o.code == 1);
        CHECK(o.err.find('\n') == o.err.size() - 1);
        CHECK((contains(o.err, "lies outside the file") || contains(o.err, "past the end")));
    }
}

TEST_CASE("weights: wrong magic, version, header size") {
    std::vector<uint8_t> b = read_bytes(tiny_weights_path());
    b[3] = 'X';
    expect_bad_weights("magic.exot", b, "bad magic: not an .exot weights file");
    b = read_bytes(tiny_weights_path());
    put<uint32_t>(b, 8, 2);
    expect_bad_weights("version.exot", b, "unsupported version 2 (this reader knows version 1)");
    b = read_bytes(tiny_weights_path());
    put<uint32_t>(b, 12, 64);
    expect_bad_weights("hsize.exot", b, "bad header size 64");
    // Not a weights file at all: a PNG.
    expect_bad_weights("png.exot", read_bytes(demo_clip_dir() + "/frame_0000.png"), "bad magic");
}

TEST_CASE("weights: offsets past the end") {
    std::vector<uint8_t> b = read_bytes(tiny_weights_path());
    put<uint64_t>(b, 24, b.size());  // config offset at the end of the file
    expect_bad_weights("cfg_off.exot", b, "config section");
    b = read_bytes(tiny_weights_path());
    put<uint64_t>(b, 40, ~uint64_t(0) - 100);  // table offset wrapping around
    expect_bad_weights("tab_off.exot", b, "tensor table");
    b = read_bytes(tiny_weights_path());
    put<uint64_t>(b, 64, b.size());  // data size beyond the file
    expect_bad_weights("data_size.exot", b, "data section");
    b = read_bytes(tiny_weights_path());
    put<uint64_t>(b, 56, data_off(b) + 1);  // misaligned data section
    expect_bad_weights("data_align.exot", b, "not 64-byte aligned");
    b = read_bytes(tiny_weights_path());
    put<uint64_t>(b, entry(b, 4) + 104, get<uint64_t>(b, 64) + 64);  // tensor beyond the data section
    fix_table_crc(b);
    expect_bad_weights("tensor_off.exot", b, "past the end of the data section");
    b = read_bytes(tiny_weights_path());
    put<uint64_t>(b, entry(b, 4) + 104, get<uint64_t>(b, entry(b, 3) + 104));  // two tensors share bytes
    fix_table_crc(b);
    expect_bad_weights("overlap.exot", b, "overlap");
}

TEST_CASE("weights: shapes inconsistent with the config") {
    std::vector<uint8_t> b = read_bytes(tiny_weights_path());
    const size_t i = find_tensor(b, "bottleneck.bias");
    put<uint32_t>(b, entry(b, i) + 84, 2);  // [32] -> [16,2]: same bytes
    put<uint32_t>(b, entry(b, i) + 88, 16);
    put<uint32_t>(b, entry(b, i) + 92, 2);
    fix_table_crc(b);
    expect_bad_weights("shape.exot", b, "tensor 'bottleneck.bias' has shape [16,2], the config implies [32]");
    // A tensor renamed: the config's tensor is missing.
    b = read_bytes(tiny_weights_path());
    b[entry(b, i) + 0] = 'X';
    fix_table_crc(b);
    expect_bad_weights("renamed.exot", b, "'bottleneck.bias'");
    // The config changed so it no longer fits the tensors.
    b = read_bytes(tiny_weights_path());
    const size_t cfg_off = get<uint64_t>(b, 24), cfg_size = get<uint64_t>(b, 32);
    std::string text(reinterpret_cast<const char*>(b.data() + cfg_off), cfg_size);
    const size_t p = text.find("hidden_dim = 32");
    REQUIRE(p != std::string::npos);
    text.replace(p, 15, "hidden_dim = 64");
    std::memcpy(b.data() + cfg_off, text.data(), cfg_size);
    put<uint32_t>(b, 72, exot::crc32(b.data() + cfg_off, cfg_size));
    expect_bad_weights("config.exot", b, "the config implies");
}

TEST_CASE("weights: checksum mismatches") {
    std::vector<uint8_t> b = read_bytes(tiny_weights_path());
    b[data_off(b) + get<uint64_t>(b, entry(b, 7) + 104)] ^= 0x40;
    expect_bad_weights("data_crc.exot", b, "checksum mismatch (corrupt data)");
    b = read_bytes(tiny_weights_path());
    b[entry(b, 1) + 100] ^= 1;
    expect_bad_weights("table_crc.exot", b, "tensor table checksum mismatch");
    b = read_bytes(tiny_weights_path());
    b[get<uint64_t>(b, 24) + 5] ^= 1;
    expect_bad_weights("config_crc.exot", b, "config checksum mismatch");
}

TEST_CASE("weights: NaN and Inf values") {
    for (float bad : {std::numeric_limits<float>::quiet_NaN(), -std::numeric_limits<float>::infinity()}) {
        std::vector<uint8_t> b = read_bytes(tiny_weights_path());
        const size_t e = entry(b, find_tensor(b, "transformer.encoder.layers.0.linear1.weight"));
        const size_t off = data_off(b) + get<uint64_t>(b, e + 104);
        put<float>(b, off + 4 * 33, bad);
        put<uint32_t>(b, e + 120, exot::crc32(b.data() + off, get<uint64_t>(b, e + 112)));
        fix_table_crc(b);
        expect_bad_weights("nonfinite.exot", b,
                           std::string("non-finite value ") + (std::isnan(bad) ? "NaN" : "Inf") + " at element 33");
    }
}

TEST_CASE("init box") {
    const std::string w = tiny_weights_path(), f = demo_clip_dir();
    expect_failure(track_args(w, f, ""), 2, "--init needs 4 numbers x,y,w,h, got ''");
    expect_failure(track_args(w, f, "1,2,3"), 2, "--init needs 4 numbers");
    expect_failure(track_args(w, f, "1,2,3,4,5"), 2, "--init needs 4 numbers");
    expect_failure(track_args(w, f, "1,2,3,"), 2, "--init");
    expect_failure(track_args(w, f, "a,b,c,d"), 2, "--init must be a finite number, got 'a'");
    expect_failure(track_args(w, f, "10,10,0,20"), 2, "--init has zero or negative size");
    expect_failure(track_args(w, f, "10,10,20,-5"), 2, "--init has zero or negative size");
    expect_failure(track_args(w, f, "nan,10,20,20"), 2, "--init must be a finite number, got 'nan'");
    expect_failure(track_args(w, f, "10,10,inf,20"), 2, "--init must be a finite number, got 'inf'");
    expect_failure(track_args(w, f, "10,10,1e999,20"), 2, "--init must be a finite number");
    expect_failure(track_args(w, f, "400,10,20,20"), 1, "initial box lies outside the 320x240 frame");
    expect_failure(track_args(w, f, "-50,10,20,20"), 1, "initial box lies outside the 320x240 frame");
    expect_failure(track_args(w, f, "10,-1e300,20,20"), 1, "initial box lies outside");
    expect_failure(track_args(w, f, "0,0,1e-300,1e-300"), 1, "is too small (crop size < 1)");
    expect_failure(track_args(w, f, "0,0,1e300,1e300"), 1, "gives a crop of inf px");
    expect_failure(track_args(w, f, "0,0,1e6,1e6"), 1, "larger than 131072");
    // No --init and no init.txt beside the frames: usage; a garbled init.txt: the file is named.
    const std::string d = rgb_clip("no_init", 2);
    expect_failure(
        "track --weights " + quoted(w) + " --frames " + quoted(d) + " --out " + quoted(scratch.path() + "/r.tsv"), 2,
        "--init x,y,w,h is required");
    std::ofstream(d + "/init.txt") << "1,2,three,4\n";
    expect_failure(
        "track --weights " + quoted(w) + " --frames " + quoted(d) + " --out " + quoted(scratch.path() + "/r.tsv"), 2,
        "init.txt must be a finite number, got 'three'");
}

TEST_CASE("frames: missing, empty, unreadable") {
    const std::string w = tiny_weights_path();
    CHECK(contains(expect_failure(track_args(w, scratch.path() + "/nowhere"), 1, "nowhere: ").err, "no such folder"));
    const std::string empty = scratch.fresh("empty");
    expect_failure(track_args(w, empty), 1, "no PNG or JPEG frames in folder");
    std::ofstream(empty + "/notes.txt") << "not a frame\n";
    fs::create_directories(empty + "/sub.png");  // a folder with a frame's name is skipped
    expect_failure(track_args(w, empty), 1, "no PNG or JPEG frames in folder");

    // Garbage with a .png name, first frame and mid-sequence.
    std::string d = rgb_clip("garbage", 4);
    std::vector<uint8_t> junk(777);
    for (size_t i = 0; i < junk.size(); ++i) junk[i] = uint8_t(i * 131 + 7);
    write_bytes(frame_name(d, 2), junk);
    expect_failure(track_args(w, d), 1, "frame_0002.png: cannot decode image");
    write_bytes(frame_name(d, 0), junk);
    expect_failure(track_args(w, d), 1, "frame_0000.png: cannot decode image");

    // A zero-byte frame.
    d = rgb_clip("zero_byte", 3);
    write_bytes(frame_name(d, 1), {});
    expect_failure(track_args(w, d), 1, "frame_0001.png: file is empty");

    // A PNG cut in half (valid header, missing data).
    d = rgb_clip("half_png", 3);
    std::vector<uint8_t> png = read_bytes(frame_name(d, 2));
    png.resize(png.size() / 2);
    write_bytes(frame_name(d, 2), png);
    expect_failure(track_args(w, d), 1, "frame_0002.png: cannot decode image");

    // A JPEG name holding PNG bytes decodes (the content decides, as with OpenCV).
    d = rgb_clip("misnamed", 2);
    fs::rename(frame_name(d, 1), frame_name(d, 1, "jpg"));
    CHECK(track_ok(d, "misnamed.tsv").size() == 2);

    // A header claiming a gigapixel frame is refused before decoding.
    d = rgb_clip("huge", 2);
    png = read_bytes(frame_name(d, 1));
    REQUIRE(png.size() > 24);
    const uint8_t big[8] = {0, 0, 0x40, 0, 0, 0, 0x40, 0};  // IHDR width, height = 16384
    std::memcpy(png.data() + 16, big, 8);
    write_bytes(frame_name(d, 1), png);
    expect_failure(track_args(w, d), 1, "frame_0001.png: image is 16384x16384, more than the 67108864 pixels");
    // Sizes stb_image's own header reader refuses without saying them are read from the IHDR.
    const uint8_t bigger[8] = {0, 1, 0, 0, 0, 1, 0, 0};  // 65536 x 65536
    std::memcpy(png.data() + 16, bigger, 8);
    write_bytes(frame_name(d, 1), png);
    expect_failure(track_args(w, d), 1, "frame_0001.png: image is 65536x65536, more than the 67108864 pixels");
}

TEST_CASE("frames: a file that is neither a folder nor a video") {
    expect_failure(track_args(tiny_weights_path(), tiny_weights_path()), 1, "tiny.exot: ");
}

TEST_CASE("frames: a size change mid-sequence is an error naming both sizes, or skipped with --skip-bad-frames") {
    const std::string d = scratch.fresh("resized");
    const int sizes[][2] = {{320, 240}, {320, 240}, {200, 300}, {40, 30}, {640, 480}, {12, 11}, {1, 1}, {320, 240}};
    const int n = int(sizeof sizes / sizeof sizes[0]);
    for (int i = 0; i < n; ++i) {
        const exot::Image src = demo_clip_frame(i);
        const int W = sizes[i][0], H = sizes[i][1];
        std::vector<uint8_t> px(size_t(W) * H * 3);
        for (int y = 0; y < H; ++y)  // nearest-neighbour rescale of the demo frame
            for (int x = 0; x < W; ++x)
                std::memcpy(&px[(size_t(y) * W + x) * 3], src.row(y * src.height / H) + (x * src.width / W) * 3, 3);
        write_png(frame_name(d, i), W, H, 3, px);
    }
    // Strict (a folder's default): the run stops at the first frame of another size, rows so far kept.
    expect_failure(track_args(tiny_weights_path(), d), 1,
                   "frame_0002.png: frame is 200x300, the tracker was initialised on a 320x240 frame");
    CHECK(read_results(scratch.path() + "/results.tsv").size() == 2);
    // --skip-bad-frames: each such frame is reported and skipped; the 320x240 ones are tracked.
    const std::string out = scratch.path() + "/resized.tsv";
    const Outcome o = run_exot("track --weights " + quoted(tiny_weights_path()) + " --frames " + quoted(d) +
                               " --init 32,102,56,56 --threads 1 --quiet --skip-bad-frames --out " + quoted(out));
    INFO("stderr: " << o.err);
    REQUIRE(o.code == 0);
    CHECK(contains(o.err, "skipped a frame: frame_0003.png: frame is 40x30, the tracker was initialised on a 320x240 frame"));
    size_t skipped = 0;
    for (size_t p = o.err.find("skipped a frame"); p != std::string::npos; p = o.err.find("skipped a frame", p + 1)) ++skipped;
    CHECK(skipped == 5);
    const auto rows = read_results(out);
    REQUIRE(rows.size() == 3);
    CHECK(rows[2][0] == "2");  // the tracker's frame count: frame_0007.png was its second tracked frame
}

TEST_CASE("frames: grayscale, RGBA, 16-bit, JPEG and BMP work") {
    const int n = 5;
    // Grayscale frames track exactly like RGB frames with R = G = B.
    const std::string gray = scratch.fresh("gray"), gray_rgb = scratch.fresh("gray_rgb");
    // RGBA frames (random alpha, which is dropped, not blended) exactly like their RGB.
    const std::string rgba = scratch.fresh("rgba"), rgb = scratch.fresh("rgb");
    const std::string gray16 = scratch.fresh("gray16"), jpeg = scratch.fresh("jpeg"), bmp = scratch.fresh("bmp");
    for (int i = 0; i < n; ++i) {
        const exot::Image im = demo_clip_frame(i);
        const size_t np = size_t(im.width) * im.height;
        std::vector<uint8_t> g(np), g3(np * 3), a4(np * 4);
        std::vector<uint16_t> g16(np);
        for (size_t p = 0; p < np; ++p) {
            const uint8_t* c = &im.rgb[p * 3];
            g[p] = uint8_t((77 * c[0] + 150 * c[1] + 29 * c[2]) >> 8);
            g3[p * 3] = g3[p * 3 + 1] = g3[p * 3 + 2] = g[p];
            for (int k = 0; k < 3; ++k) a4[p * 4 + k] = c[k];
            a4[p * 4 + 3] = uint8_t(p * 2654435761u >> 24);
            g16[p] = uint16_t(g[p] << 8 | uint8_t(p * 40503u >> 8));  // high byte = the 8-bit value
        }
        write_png(frame_name(gray, i), im.width, im.height, 1, g);
        write_png(frame_name(gray_rgb, i), im.width, im.height, 3, g3);
        write_png(frame_name(rgba, i), im.width, im.height, 4, a4);
        write_png(frame_name(rgb, i), im.width, im.height, 3, im.rgb);
        REQUIRE(stbi_write_jpg(frame_name(jpeg, i, "jpg").c_str(), im.width, im.height, 3, im.rgb.data(), 90) != 0);
        REQUIRE(stbi_write_bmp((bmp + "/tmp.bmp").c_str(), im.width, im.height, 3, im.rgb.data()) != 0);
        // The folder lists PNG and JPEG names only; a BMP behind a .png name decodes by content.
        fs::rename(bmp + "/tmp.bmp", frame_name(bmp, i));
        write_png16_gray(frame_name(gray16, i), im.width, im.height, g16);
    }
    const auto gray_rows = track_ok(gray_rgb, "gray_rgb.tsv");
    CHECK(track_ok(gray, "gray.tsv") == gray_rows);
    // 16-bit samples are reduced to their high byte, as OpenCV's IMREAD_COLOR does.
    CHECK(track_ok(gray16, "gray16.tsv") == gray_rows);
    const auto rgb_rows = track_ok(rgb, "rgb.tsv");
    CHECK(track_ok(rgba, "rgba.tsv") == rgb_rows);
    CHECK(track_ok(bmp, "bmp.tsv") == rgb_rows);
    CHECK(track_ok(jpeg, "jpeg.tsv").size() == size_t(n));
}

TEST_CASE("bad option values and usage") {
    const std::string base = track_args(tiny_weights_path(), demo_clip_dir());
    expect_failure(base + " --threads -1", 2, "--threads must be in 1..256, got -1");
    expect_failure(base + " --threads 0", 2, "--threads must be in 1..256, got 0");
    expect_failure(base + " --threads abc", 2, "--threads must be an integer, got 'abc'");
    expect_failure(base + " --threads 99999999999999999999", 2, "--threads must be an integer");
    expect_failure(base + " --threads ''", 2, "--threads must be an integer, got ''");
    expect_failure(base + " --epsilon abc", 2, "--epsilon must be a finite number, got 'abc'");
    expect_failure(base + " --epsilon -1", 2, "--epsilon must be >= 0");
    expect_failure(base + " --epsilon nan", 2, "--epsilon must be a finite number");
    expect_failure(base + " --exit-window 0", 2, "--exit-window must be in 1..");
    expect_failure(base + " --exit-window 2.5", 2, "--exit-window must be an integer");
    expect_failure(base + " --exit-threshold xyz", 2, "--exit-threshold must be a finite number");
    expect_failure(base + " --bogus", 2, "unknown option --bogus");
    expect_failure(base + " --quiet=1", 2, "--quiet takes no value");
    expect_failure(base + " --epsilon", 2, "--epsilon needs a value");
    expect_failure("track --frames " + quoted(demo_clip_dir()) + " --out x.tsv", 2, "--weights is required");
    expect_failure("track --weights " + quoted(tiny_weights_path()) + " --frames " + quoted(demo_clip_dir()) +
                       " --init 32,102,56,56 --out " + quoted(scratch.path() + "/missing_dir/r.tsv"),
                   1, "missing_dir/r.tsv: cannot create");
    expect_failure("frobnicate", 2, "unknown command 'frobnicate'");
    const Outcome none = run_exot("");
    CHECK(none.code == 2);
    CHECK(contains(none.err, "usage: exot COMMAND"));
}
