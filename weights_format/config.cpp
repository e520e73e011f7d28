// The config section: ordered "key = value" text with typed accessors.
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "weights_format/key_value_text.h"
#include "weights_format/weights_file.h"

namespace exot {
namespace {

bool valid_key(const std::string& k) {
    if (k.empty()) return false;
    for (char c : k)
        if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
    return true;
}

std::vector<std::string> split_commas(const std::string& v) {
    std::vector<std::string> out;
    std::stringstream ss(v);
    std::string item;
    while (std::getline(ss, item, ',')) out.push_back(trim_blanks(item));
    return out;
}

// Config text quoted in a message: control bytes as \xNN (messages stay one printable line),
// and at most 200 characters.
std::string quoted(const std::string& s) {
    static const char* hex = "0123456789abcdef";
    std::string out;
    for (unsigned char c : s.substr(0, 200)) {
        if (c < 0x20 || c == 0x7f) {
            out += "\\x";
            out += hex[c >> 4];
            out += hex[c & 15];
        } else {
            out += static_cast<char>(c);
        }
    }
    return out + (s.size() > 200 ? "..." : "");
}

}  // namespace

void WeightsConfig::fail(const std::string& key, const std::string& what) const {
    throw WeightsError(source + ": config key '" + key + "' " + quoted(what));
}

void WeightsConfig::set(const std::string& key, const std::string& value) {
    auto it = index_.find(key);
    if (it != index_.end()) {
        items_[it->second].second = value;
        return;
    }
    index_[key] = items_.size();
    items_.emplace_back(key, value);
}

bool WeightsConfig::has(const std::string& key) const { return index_.count(key) != 0; }

const std::string& WeightsConfig::str(const std::string& key) const {
    auto it = index_.find(key);
    if (it == index_.end()) fail(key, "is missing");
    return items_[it->second].second;
}

int64_t WeightsConfig::i64(const std::string& key) const {
    const std::string& v = str(key);
    errno = 0;
    char* end = nullptr;
    const long long x = std::strtoll(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || errno == ERANGE) fail(key, "is not an integer: '" + v + "'");
    return x;
}

double WeightsConfig::f64(const std::string& key) const {
    const std::string& v = str(key);
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !std::isfinite(x)) fail(key, "is not a finite number: '" + v + "'");
    return x;
}

std::vector<double> WeightsConfig::f64_list(const std::string& key) const {
    std::vector<double> out;
    for (const std::string& s : split_commas(str(key))) {
        char* end = nullptr;
        const double x = std::strtod(s.c_str(), &end);
        if (s.empty() || *end != '\0' || !std::isfinite(x)) fail(key, "has a bad list element: '" + s + "'");
        out.push_back(x);
    }
    return out;
}

std::vector<int64_t> WeightsConfig::i64_list(const std::string& key) const {
    std::vector<int64_t> out;
    for (const std::string& s : split_commas(str(key))) {
        errno = 0;
        char* end = nullptr;
        const long long x = std::strtoll(s.c_str(), &end, 10);
        if (s.empty() || *end != '\0' || errno == ERANGE) fail(key, "has a bad list element: '" + s + "'");
        out.push_back(x);
    }
    return out;
}

WeightsConfig parse_config(const std::string& text, const std::string& source) {
    WeightsConfig cfg;
    cfg.source = source;
    for (const KeyValueLine& l : split_key_value_lines(text, KeyValueComments::WholeLine)) {
        const std::string where = source + ": config line " + std::to_string(l.line_no);
        if (!l.has_equals) throw WeightsError(where + " has no '=': '" + quoted(l.text) + "'");
        if (!valid_key(l.key)) throw WeightsError(where + " has a bad key: '" + quoted(l.key) + "'");
        if (cfg.has(l.key)) throw WeightsError(source + ": config key '" + l.key + "' appears twice");
        cfg.set(l.key, l.value);
    }
    return cfg;
}

}  // namespace exot
