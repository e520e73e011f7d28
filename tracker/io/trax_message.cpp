#include "tracker/io/trax_message.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace exot {
namespace trax {
namespace {

constexpr size_t kMaxKey = 64;

bool same_ignoring_case(const std::string& a, const char* b) {
    if (a.size() != std::strlen(b)) return false;
    for (size_t i = 0; i < a.size(); ++i)
        if (std::tolower(static_cast<unsigned char>(a[i])) != b[i]) return false;
    return true;
}

// One argument as scanned: its unescaped text, and where the first unescaped '=' was (npos: none).
struct Token {
    std::string text;
    size_t eq = std::string::npos;
};

void add_token(const Token& t, Message* m) {
    if (t.eq != std::string::npos) {
        const std::string key = t.text.substr(0, t.eq);
        if (valid_key(key)) {
            m->properties.emplace_back(key, t.text.substr(t.eq + 1));
            return;
        }
    }
    m->arguments.push_back(t.text);
}

void append_escaped(std::string& out, const std::string& s) {
    for (char c : s) {
        if (c == '\n') {
            out += "\\n";
            continue;
        }
        if (c == '"' || c == '\\') out += '\\';
        out += c;
    }
}

double parse_finite(const std::string& s, const std::string& what) {
    const char* b = s.c_str();
    while (*b == ' ') ++b;
    char* end = nullptr;
    const double v = std::strtod(b, &end);
    while (end && *end == ' ') ++end;
    if (end == b || *end != '\0' || !std::isfinite(v))
        throw ProtocolError(what + ": '" + s + "' is not a finite number");
    return v;
}

int base64_value(char c) {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
}

}  // namespace

const char* message_name(MessageType t) {
    switch (t) {
        case MessageType::Hello: return "hello";
        case MessageType::Initialize: return "initialize";
        case MessageType::Frame: return "frame";
        case MessageType::State: return "state";
        case MessageType::Quit: return "quit";
    }
    return "?";
}

std::string Message::property(const std::string& key, const std::string& def) const {
    for (auto it = properties.rbegin(); it != properties.rend(); ++it)
        if (it->first == key) return it->second;
    return def;
}

bool valid_key(const std::string& key) {
    if (key.empty() || key.size() > kMaxKey) return false;
    for (char c : key)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_')) return false;
    return true;
}

bool parse_message(const std::string& raw, Message* out) {
    std::string line = raw;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t plen = std::strlen(kPrefix);
    if (line.compare(0, plen, kPrefix) != 0) return false;
    size_t i = plen;
    std::string name;
    while (i < line.size() && std::isalnum(static_cast<unsigned char>(line[i]))) name += line[i++];
    if (i < line.size() && line[i] != ' ')
        throw ProtocolError("message name '" + name + line[i] + "...' has a character other than a letter or digit");
    Message m;
    const MessageType types[] = {MessageType::Hello, MessageType::Initialize, MessageType::Frame, MessageType::State,
                                 MessageType::Quit};
    bool known = false;
    for (MessageType t : types)
        if (same_ignoring_case(name, message_name(t))) {
            m.type = t;
            known = true;
        }
    if (!known) throw ProtocolError("unknown message '" + name + "'");

    while (i < line.size()) {
        if (line[i] == ' ') {
            ++i;
            continue;
        }
        Token t;
        const bool quoted = line[i] == '"';
        if (quoted) ++i;
        bool closed = false;
        while (i < line.size()) {
            const char c = line[i++];
            if (c == '\\') {
                if (i >= line.size()) throw ProtocolError("a backslash ends the line (an escape needs a character)");
                const char e = line[i++];
                t.text += e == 'n' ? '\n' : e;
            } else if (quoted && c == '"') {
                closed = true;
                break;
            } else if (!quoted && c == ' ') {
                break;
            } else if (!quoted && c == '"') {
                throw ProtocolError("a double quote inside the unquoted argument '" + t.text + "' (escape it as \\\")");
            } else {
                if (c == '=' && t.eq == std::string::npos) t.eq = t.text.size();
                t.text += c;
            }
        }
        if (quoted && !closed) throw ProtocolError("unterminated quoted argument \"" + t.text);
        if (quoted && i < line.size() && line[i] != ' ')
            throw ProtocolError("text right after the closing quote of \"" + t.text + "\"");
        add_token(t, &m);
    }
    *out = std::move(m);
    return true;
}

std::string format_message(const Message& m) {
    std::string s = kPrefix;
    s += message_name(m.type);
    for (const std::string& a : m.arguments) {
        s += " \"";
        append_escaped(s, a);
        s += '"';
    }
    for (const auto& p : m.properties) {
        if (!valid_key(p.first)) throw std::invalid_argument("TraX property key '" + p.first + "' is not valid");
        s += " \"" + p.first + "=";
        append_escaped(s, p.second);
        s += '"';
    }
    s += '\n';
    return s;
}

std::array<double, 4> parse_rectangle(const std::string& s) {
    if (s.compare(0, 5, "mask:") == 0) throw ProtocolError("region '" + s.substr(0, 40) + "...' is a mask; this tracker takes rectangles");
    std::vector<std::string> parts;
    size_t start = 0;
    while (true) {
        const size_t comma = s.find(',', start);
        parts.push_back(s.substr(start, comma - start));
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    if (parts.size() != 4)
        throw ProtocolError("region '" + s + "' has " + std::to_string(parts.size()) +
                            " values; a rectangle is x,y,w,h (this tracker announced trax.region=rectangle)");
    std::array<double, 4> r{};
    for (int k = 0; k < 4; ++k) r[k] = parse_finite(parts[k], "region");
    return r;
}

std::string format_rectangle(const std::array<double, 4>& r) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g", r[0], r[1], r[2], r[3]);
    return buf;
}

ImageArgument parse_image_argument(const std::string& s) {
    ImageArgument img;
    // A URI scheme: lower-case letters, '+', '.', '-' before the first ':' (a bare path has none).
    size_t colon = std::string::npos;
    for (size_t i = 0; i < s.size() && i < 16; ++i) {
        const char c = s[i];
        if ((c >= 'a' && c <= 'z') || c == '+' || c == '.' || c == '-') continue;
        if (c == ':' && i > 0) colon = i;
        break;
    }
    if (colon == std::string::npos) {
        if (s.empty()) throw ProtocolError("empty image argument");
        img.kind = ImageArgument::Kind::Path;
        img.path = s;
        return img;
    }
    const std::string scheme = s.substr(0, colon), rest = s.substr(colon + 1);
    if (scheme == "file") {
        img.kind = ImageArgument::Kind::Path;
        img.path = rest.compare(0, 2, "//") == 0 ? rest.substr(2) : rest;
        if (img.path.empty()) throw ProtocolError("image argument '" + s + "' names no file");
        return img;
    }
    if (scheme == "image") {
        img.kind = ImageArgument::Kind::Memory;
        const size_t a = rest.find(';'), b = a == std::string::npos ? a : rest.find(';', a + 1),
                     c = b == std::string::npos ? b : rest.find(';', b + 1);
        if (c == std::string::npos) throw ProtocolError("memory image '" + s.substr(0, 40) + "' is not image:W;H;FORMAT;DATA");
        const double w = parse_finite(rest.substr(0, a), "memory image width");
        const double h = parse_finite(rest.substr(a + 1, b - a - 1), "memory image height");
        if (w < 1 || h < 1 || w > 65536 || h > 65536 || w != std::floor(w) || h != std::floor(h))
            throw ProtocolError("memory image size " + rest.substr(0, b) + " is not two integers in 1..65536");
        img.width = static_cast<int>(w);
        img.height = static_cast<int>(h);
        img.format = rest.substr(b + 1, c - b - 1);
        const size_t per_pixel = img.format == "rgb" ? 3 : img.format == "gray8" ? 1 : img.format == "gray16" ? 2 : 0;
        if (!per_pixel) throw ProtocolError("memory image format '" + img.format + "' is not rgb, gray8 or gray16");
        img.bytes = base64_decode(rest.substr(c + 1));
        const size_t want = size_t(img.width) * img.height * per_pixel;
        if (img.bytes.size() != want)
            throw ProtocolError("memory image holds " + std::to_string(img.bytes.size()) + " bytes, " +
                                std::to_string(img.width) + "x" + std::to_string(img.height) + " " + img.format +
                                " needs " + std::to_string(want));
        return img;
    }
    if (scheme == "data") {
        img.kind = ImageArgument::Kind::Data;
        const size_t semi = rest.find(';');
        if (semi == std::string::npos) throw ProtocolError("data image '" + s.substr(0, 40) + "' is not data:MIME;BASE64");
        img.format = rest.substr(0, semi);
        std::string body = rest.substr(semi + 1);
        if (body.compare(0, 7, "base64,") == 0) body = body.substr(7);
        if (img.format != "image/jpeg" && img.format != "image/png")
            throw ProtocolError("data image type '" + img.format + "' is not image/jpeg or image/png");
        img.bytes = base64_decode(body);
        if (img.bytes.empty()) throw ProtocolError("data image holds no bytes");
        return img;
    }
    img.kind = ImageArgument::Kind::Url;
    img.path = s;
    return img;
}

std::vector<uint8_t> base64_decode(const std::string& s) {
    std::vector<uint8_t> out;
    out.reserve(s.size() / 4 * 3);
    uint32_t acc = 0;
    int bits = 0, padding = 0;
    size_t symbols = 0;
    for (char c : s) {
        if (c == '=') {
            ++padding;
            continue;
        }
        if (padding) throw ProtocolError("base64 data continues after its '=' padding");
        const int v = base64_value(c);
        if (v < 0) throw ProtocolError(std::string("base64 data has the character '") + c + "'");
        ++symbols;
        acc = (acc << 6) | uint32_t(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(static_cast<uint8_t>(acc >> bits));
            acc &= (1u << bits) - 1;
        }
    }
    if (symbols % 4 == 1 || padding > 2 || (padding && (symbols + padding) % 4 != 0))
        throw ProtocolError("base64 data is truncated (" + std::to_string(symbols) + " symbols)");
    return out;
}

std::string base64_encode(const uint8_t* data, size_t size) {
    static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((size + 2) / 3 * 4);
    for (size_t i = 0; i < size; i += 3) {
        const uint32_t n = (uint32_t(data[i]) << 16) | (i + 1 < size ? uint32_t(data[i + 1]) << 8 : 0) |
                           (i + 2 < size ? uint32_t(data[i + 2]) : 0);
        out += k[(n >> 18) & 63];
        out += k[(n >> 12) & 63];
        out += i + 1 < size ? k[(n >> 6) & 63] : '=';
        out += i + 2 < size ? k[n & 63] : '=';
    }
    return out;
}

}  // namespace trax
}  // namespace exot
