// libFuzzer target: bytes -> WeightsFile (in memory) -> EXOT config -> parameter check ->
// packed weights -> a tracker run on a small synthetic frame. Any input must end in an
// exception or in success -- never a crash or a sanitizer report. Each input is tried twice:
// as it is, and with its file size and checksums recomputed, so that mutations get past the
// checksums to the parsers and the network behind them.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>
#include <memory>
#include <vector>

#include "tracker/core/tracking_loop.h"
#include "tracker/model/param_spec.h"
#include "weights_format/weights_file.h"

namespace {

uint64_t u64(const std::vector<uint8_t>& b, size_t off) {
    uint64_t v;
    std::memcpy(&v, b.data() + off, 8);
    return v;
}
void put32(std::vector<uint8_t>& b, size_t off, uint32_t v) { std::memcpy(b.data() + off, &v, 4); }
bool inside(uint64_t off, uint64_t len, uint64_t size) { return off <= size && len <= size - off; }

// Rewrites the header's file size and every checksum whose bytes lie inside the buffer.
void fix_checksums(std::vector<uint8_t>& b) {
    const uint64_t size = b.size();
    const uint64_t v = size;
    std::memcpy(b.data() + 16, &v, 8);
    const uint64_t cfg_off = u64(b, 24), cfg_size = u64(b, 32), tab_off = u64(b, 40), count = u64(b, 48);
    const uint64_t data_off = u64(b, 56), data_size = u64(b, 64);
    if (inside(cfg_off, cfg_size, size)) put32(b, 72, exot::crc32(b.data() + cfg_off, cfg_size));
    if (count > 100000 || !inside(tab_off, count * 128, size)) return;
    const bool data_ok = inside(data_off, data_size, size);
    for (uint64_t i = 0; i < count && data_ok; ++i) {
        const size_t e = tab_off + 128 * i;
        const uint64_t off = u64(b, e + 104), nbytes = u64(b, e + 112);
        if (inside(off, nbytes, data_size)) put32(b, e + 120, exot::crc32(b.data() + data_off + off, nbytes));
    }
    put32(b, 76, exot::crc32(b.data() + tab_off, count * 128));
}

exot::Image test_frame() {
    exot::Image im;
    im.width = 48;
    im.height = 40;
    im.rgb.resize(size_t(im.width) * im.height * 3);
    for (size_t i = 0; i < im.rgb.size(); ++i) im.rgb[i] = uint8_t(i * 37 + (i / 150) * 11);
    return im;
}

void try_load(const uint8_t* data, size_t size) {
    try {
        auto file = std::make_shared<const exot::WeightsFile>(data, size, "fuzz.exot");
        const exot::ExotConfig cfg = exot::parse_exot_config(file->config());
        exot::check_params(*file, cfg);
        const auto weights = exot::ExotWeights::load(file);
        // The crop sizes are the only config values the tensors do not bound; keep runs small.
        if (cfg.search_size > 128 || cfg.template_size > 64) return;
        static const exot::Image frame = test_frame();
        exot::TrackingLoop tracker(weights);
        tracker.initialize(frame, exot::Box{10, 8, 12, 10});
        for (int i = 0; i < 2; ++i) tracker.track(frame);
    } catch (const std::exception&) {
        // Rejected with a message: fine.
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    try_load(data, size);
    if (size >= 128) {
        std::vector<uint8_t> fixed(data, data + size);
        fix_checksums(fixed);
        try_load(fixed.data(), fixed.size());
    }
    return 0;
}
