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
        if (key != "odin_epsilon" && key != "exit_threshold" && key != "exit_window")
            throw std::runtime_error(where + "unknown key '" + key +
                                     "' (known: odin_epsilon, exit_threshold, exit_window)");
        if (!seen.insert(key).second) throw std::runtime_error(where + "'" + key + "' is set twice");
        errno = 0;
        char* end = nullptr;
        if (key == "exit_window") {
            const long w = std::strtol(value.c_str(), &end, 10);
            if (value.empty() || *end != '\0' || errno == ERANGE || w < 1 || w > (1 << 20))
                throw std::runtime_error(where + "exit_window must be an integer in 1..1048576, got '" + value + "'");
            opt.exit_window = static_cast<int>(w);
            continue;
        }
        const double v = std::strtod(value.c_str(), &end);
        if (value.empty() || *end != '\0' || !std::isfinite(v))
            throw std::runtime_error(where + key + " must be a finite number, got '" + value + "'");
        if (key == "odin_epsilon") {
            if (v < 0) throw std::runtime_error(where + "odin_epsilon must be >= 0, got '" + value + "'");
            opt.epsilon = v;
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
    write_text_file(path, out.str());
}

}  // namespace exot
