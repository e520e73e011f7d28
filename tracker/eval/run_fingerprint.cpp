#include "tracker/eval/run_fingerprint.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

namespace exot {
namespace {

// The fewest digits that read back to the same double (as the scores file writes numbers).
std::string shortest(double v) {
    if (std::isnan(v)) return "nan";
    char buf[64];
    for (int digits = 1; digits <= 17; ++digits) {
        std::snprintf(buf, sizeof buf, "%.*g", digits, v + 0.0);
        if (std::strtod(buf, nullptr) == v) break;
    }
    return buf;
}

}  // namespace

std::string weights_fingerprint(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw std::runtime_error(path + ": cannot open the weights file to fingerprint it");
    uint64_t h = 0xcbf29ce484222325ull;
    uint64_t size = 0;
    std::vector<char> buf(1 << 20);
    while (f) {
        f.read(buf.data(), static_cast<std::streamsize>(buf.size()));
        const std::streamsize n = f.gcount();
        for (std::streamsize i = 0; i < n; ++i) {
            h ^= static_cast<unsigned char>(buf[static_cast<size_t>(i)]);
            h *= 0x100000001b3ull;
        }
        size += static_cast<uint64_t>(n);
    }
    if (f.bad()) throw std::runtime_error(path + ": read error while fingerprinting the weights file");
    char out[64];
    std::snprintf(out, sizeof out, "fnv1a64:%016llx:%llu", static_cast<unsigned long long>(h),
                  static_cast<unsigned long long>(size));
    return out;
}

RunFingerprint run_fingerprint(const std::string& weights_fp, const ExotConfig& config, const TrackerOptions& opt,
                               Precision precision) {
    RunFingerprint f;
    f.weights = weights_fp;
    f.settings = resolve_settings(config, opt);
    f.precision = precision;
    f.recorded = true;
    return f;
}

namespace {
// The hold's own threshold, or "exit_threshold" when it follows the exit threshold.
std::string hold_text(double v) { return std::isnan(v) ? "exit_threshold" : shortest(v); }
}  // namespace

std::string fingerprint_words(const RunFingerprint& f) {
    const ResolvedSettings& s = f.settings;
    return "odin_epsilon=" + shortest(s.epsilon) + " exit_window=" + std::to_string(s.exit_window) +
           " exit_threshold=" + shortest(s.exit_threshold) + " exit_hold=" + (s.exit_hold ? "1" : "0") +
           " odin=" + (s.odin ? "1" : "0") + " exit_frames_on=" + std::to_string(s.exit_frames_on) +
           " exit_frames_off=" + std::to_string(s.exit_frames_off) + " hold_threshold=" + hold_text(s.hold_threshold) +
           " precision=" + precision_name(f.precision) + " weights=" + (f.weights.empty() ? "unknown" : f.weights);
}

RunFingerprint parse_fingerprint(const std::vector<std::pair<std::string, std::string>>& words) {
    RunFingerprint f;
    int seen = 0;
    for (const auto& [key, value] : words) {
        const double v = std::strtod(value.c_str(), nullptr);
        if (key == "odin_epsilon")
            f.settings.epsilon = v, seen |= 1;
        else if (key == "exit_window")
            f.settings.exit_window = static_cast<int>(v), seen |= 2;
        else if (key == "exit_threshold")
            f.settings.exit_threshold = v, seen |= 4;
        else if (key == "exit_hold")
            f.settings.exit_hold = v != 0, seen |= 8;
        else if (key == "odin")
            f.settings.odin = v != 0, seen |= 16;
        else if (key == "weights")
            f.weights = value == "unknown" ? "" : value, seen |= 32;
        else if (key == "exit_frames_on")
            f.settings.exit_frames_on = static_cast<int>(v), seen |= 64;
        else if (key == "exit_frames_off")
            f.settings.exit_frames_off = static_cast<int>(v), seen |= 128;
        else if (key == "hold_threshold")
            f.settings.hold_threshold = value == "exit_threshold" ? NAN : v, seen |= 256;
        else if (key == "precision" && !parse_precision(value, &f.precision))
            seen |= 1 << 30;   // a precision this build does not know: not a fingerprint it can match
    }
    f.recorded = seen == 511 && !f.weights.empty();
    return f;
}

std::string fingerprint_differences(const RunFingerprint& a, const RunFingerprint& b) {
    if (!a.recorded) return "no fingerprint recorded (written by an older exot or by hand)";
    std::string o;
    auto item = [&](const std::string& key, const std::string& x, const std::string& y) {
        if (x != y) o += (o.empty() ? "" : ", ") + key + " " + x + " -> " + y;
    };
    const ResolvedSettings &s = a.settings, &t = b.settings;
    item("weights", a.weights, b.weights);
    item("odin_epsilon", shortest(s.epsilon), shortest(t.epsilon));
    item("exit_window", std::to_string(s.exit_window), std::to_string(t.exit_window));
    item("exit_threshold", shortest(s.exit_threshold), shortest(t.exit_threshold));
    item("exit_hold", s.exit_hold ? "1" : "0", t.exit_hold ? "1" : "0");
    item("odin", s.odin ? "1" : "0", t.odin ? "1" : "0");
    item("exit_frames_on", std::to_string(s.exit_frames_on), std::to_string(t.exit_frames_on));
    item("exit_frames_off", std::to_string(s.exit_frames_off), std::to_string(t.exit_frames_off));
    item("hold_threshold", hold_text(s.hold_threshold), hold_text(t.hold_threshold));
    item("precision", precision_name(a.precision), precision_name(b.precision));
    return o;
}

}  // namespace exot
