// The config section: ordered "key = value" text with typed accessors.
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "weights_format/weights_file.h"

namespace exot {
namespace {

std::string trim(const std::string& s) {
    size_t b = 0, e = s.size();
    while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
    while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
    return s.substr(b, e - b);
}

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
    while (std::getline(ss, item, ',')) out.push_back(trim(item));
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
    std::stringstream ss(text);
    std::string line;
    int lineno = 0;
    while (std::getline(ss, line)) {
        ++lineno;
        const std::string t = trim(line);
        if (t.empty() || t[0] == '#') continue;
        const size_t eq = t.find('=');
        if (eq == std::string::npos)
            throw WeightsError(source + ": config line " + std::to_string(lineno) + " has no '=': '" + quoted(t) + "'");
        const std::string key = trim(t.substr(0, eq)), value = trim(t.substr(eq + 1));
        if (!valid_key(key))
            throw WeightsError(source + ": config line " + std::to_string(lineno) + " has a bad key: '" + quoted(key) + "'");
        if (cfg.has(key))
            throw WeightsError(source + ": config key '" + key + "' appears twice");
        cfg.set(key, value);
    }
    return cfg;
}

}  // namespace exot
