#include "tracker/cli/args.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace exot {

CliArgs::CliArgs(int argc, char** argv, const std::vector<std::string>& value_options,
                 const std::vector<std::string>& flag_options) {
    auto in = [](const std::vector<std::string>& v, const std::string& s) {
        return std::find(v.begin(), v.end(), s) != v.end();
    };
    for (int i = 0; i < argc; ++i) {
        std::string a = argv[i];
        if (a.size() > 2 && a.compare(0, 2, "--") == 0) {
            std::string key = a.substr(2), val;
            const size_t eq = key.find('=');
            const bool inline_value = eq != std::string::npos;
            if (inline_value) {
                val = key.substr(eq + 1);
                key = key.substr(0, eq);
            }
            if (in(flag_options, key)) {
                if (inline_value) throw UsageError("--" + key + " takes no value");
                flags_[key] = true;
            } else if (in(value_options, key)) {
                if (!inline_value) {
                    if (i + 1 >= argc) throw UsageError("--" + key + " needs a value");
                    val = argv[++i];
                }
                values_[key].push_back(val);
            } else {
                throw UsageError("unknown option --" + key);
            }
        } else {
            positional_.push_back(a);
        }
    }
}

std::string CliArgs::str(const std::string& opt, const std::string& def) const {
    auto it = values_.find(opt);
    return it == values_.end() ? def : it->second.back();
}

std::string CliArgs::required(const std::string& opt) const {
    if (!has(opt)) throw UsageError("--" + opt + " is required");
    return str(opt);
}

std::vector<std::string> CliArgs::all(const std::string& opt) const {
    auto it = values_.find(opt);
    return it == values_.end() ? std::vector<std::string>{} : it->second;
}

int CliArgs::integer(const std::string& opt, int def, int min, int max) const {
    if (!has(opt)) return def;
    const std::string s = str(opt);
    errno = 0;
    char* end = nullptr;
    const long v = std::strtol(s.c_str(), &end, 10);
    if (s.empty() || *end != '\0' || errno == ERANGE)
        throw UsageError("--" + opt + " must be an integer, got '" + s + "'");
    if (v < min || v > max)
        throw UsageError("--" + opt + " must be in " + std::to_string(min) + ".." + std::to_string(max) + ", got " + s);
    return static_cast<int>(v);
}

double CliArgs::number(const std::string& opt, double def) const {
    return has(opt) ? parse_number(str(opt), "--" + opt) : def;
}

double parse_number(const std::string& s, const std::string& what) {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || *end != '\0' || !std::isfinite(v))
        throw UsageError(what + " must be a finite number, got '" + s + "'");
    return v;
}

std::vector<double> parse_number_list(const std::string& s, const std::string& what) {
    std::vector<double> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ',')) out.push_back(parse_number(item, what));
    if (!s.empty() && s.back() == ',') throw UsageError(what + " has an empty element: '" + s + "'");
    return out;
}

}  // namespace exot
