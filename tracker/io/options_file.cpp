#include "tracker/io/options_file.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "tracker/io/text_file.h"
#include "weights_format/key_value_text.h"

namespace exot {
namespace {

// The shortest %.Ng form that parses back to exactly v.
std::string shortest(double v) {
    char buf[40];
    for (int prec = 1; prec <= 17; ++prec) {
        std::snprintf(buf, sizeof buf, "%.*g", prec, v);
        if (std::strtod(buf, nullptr) == v) break;
    }
    return buf;
}

}  // namespace

void read_options_file(const std::string& path, TrackerOptions& opt) {
    const std::string text = read_text_file(path, "the options file");
    std::set<std::string> seen;
    for (const KeyValueLine& l : split_key_value_lines(text, KeyValueComments::Trailing)) {
        const std::string where = path + ":" + std::to_string(l.line_no) + ": ";
        if (!l.has_equals) throw std::runtime_error(where + "expected 'key = value', got '" + l.text + "'");
        const std::string& key = l.key;
        const std::string& value = l.value;
        if (key != "odin_epsilon" && key != "exit_threshold" && key != "exit_window" && key != "exit_hold" &&
            key != "exit_frames_on" && key != "exit_frames_off" && key != "hold_threshold")
            throw std::runtime_error(where + "unknown key '" + key +
                                     "' (known: odin_epsilon, exit_threshold, exit_window, exit_hold, "
                                     "exit_frames_on, exit_frames_off, hold_threshold)");
        if (!seen.insert(key).second) throw std::runtime_error(where + "'" + key + "' is set twice");
        errno = 0;
        char* end = nullptr;
        if (key == "exit_window" || key == "exit_hold" || key == "exit_frames_on" || key == "exit_frames_off") {
            const long lo = key == "exit_hold" ? 0 : 1, hi = key == "exit_hold" ? 1 : (1 << 20);
            const long w = std::strtol(value.c_str(), &end, 10);
            if (value.empty() || *end != '\0' || errno == ERANGE || w < lo || w > hi)
                throw std::runtime_error(where + key + " must be an integer in " + std::to_string(lo) + ".." +
                                         std::to_string(hi) + ", got '" + value + "'");
            int& field = key == "exit_window" ? opt.exit_window
                         : key == "exit_hold" ? opt.exit_hold
                         : key == "exit_frames_on" ? opt.exit_frames_on
                                                   : opt.exit_frames_off;
            field = static_cast<int>(w);
            continue;
        }
        const double v = std::strtod(value.c_str(), &end);
        if (value.empty() || *end != '\0' || !std::isfinite(v))
            throw std::runtime_error(where + key + " must be a finite number, got '" + value + "'");
        if (key == "odin_epsilon") {
            if (v < 0) throw std::runtime_error(where + "odin_epsilon must be >= 0, got '" + value + "'");
            opt.epsilon = v;
        } else if (key == "hold_threshold") {
            opt.hold_threshold = v;
        } else {
            opt.exit_threshold = v;
        }
    }
}

void write_options_file(const std::string& path, const TrackerOptions& opt, const std::string& comment) {
    if (!(opt.epsilon >= 0) || !std::isfinite(opt.epsilon) || opt.exit_window < 1 || !std::isfinite(opt.exit_threshold))
        throw std::invalid_argument("write_options_file: epsilon, exit_window and exit_threshold must all be set");
    std::ostringstream out;
    std::istringstream c(comment);
    for (std::string l; std::getline(c, l);) out << "# " << l << "\n";
    out << "odin_epsilon = " << shortest(opt.epsilon) << "\n"
        << "exit_threshold = " << shortest(opt.exit_threshold) << "\n"
        << "exit_window = " << opt.exit_window << "\n";
    // The tracker settings the values were chosen with, so track and eval run the same way.
    if (opt.exit_hold >= 0) out << "exit_hold = " << opt.exit_hold << "\n";
    if (std::isfinite(opt.hold_threshold)) out << "hold_threshold = " << shortest(opt.hold_threshold) << "\n";
    if (opt.exit_frames_on != 1) out << "exit_frames_on = " << opt.exit_frames_on << "\n";
    if (opt.exit_frames_off != 1) out << "exit_frames_off = " << opt.exit_frames_off << "\n";
    write_text_file(path, out.str());
}

}  // namespace exot
