#include "tracker/io/results_json.h"

#include <cmath>
#include <cstdio>

namespace exot {

namespace {

// %.17g / %.9g keep doubles / floats round-trip exact, as in results.tsv.
void number(std::string& out, const char* key, double v, bool is_float) {
    out += '"';
    out += key;
    out += "\":";
    if (!std::isfinite(v)) {
        out += "null";
        return;
    }
    char buf[40];
    std::snprintf(buf, sizeof buf, is_float ? "%.9g" : "%.17g", v);
    out += buf;
}

}  // namespace

std::string json_string(const std::string& s) {
    std::string out = "\"";
    for (unsigned char c : s) {
        if (c == '"' || c == '\\') {
            out += '\\';
            out += static_cast<char>(c);
        } else if (c < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", c);
            out += buf;
        } else {
            out += static_cast<char>(c);
        }
    }
    return out + "\"";
}

std::string format_json_line(const FrameResult& r, int frame_width, int frame_height, const std::string& name) {
    double dx = 0, dy = 0;
    center_offset(r.box, frame_width, frame_height, &dx, &dy);
    std::string s = "{\"frame\":" + std::to_string(r.frame) + ",\"name\":" + json_string(name) + ",\"box\":{";
    number(s, "x", r.box.x, false);
    s += ',';
    number(s, "y", r.box.y, false);
    s += ',';
    number(s, "w", r.box.w, false);
    s += ',';
    number(s, "h", r.box.h, false);
    s += "},";
    number(s, "conf", r.conf, true);
    s += ',';
    number(s, "score", r.score, true);
    s += ',';
    number(s, "score_perturbed", r.score_perturbed, true);
    s += ',';
    number(s, "score_avg", r.score_avg, true);
    s += r.exit ? ",\"exit\":true" : ",\"exit\":false";
    s += r.non_finite ? ",\"non_finite\":true," : ",\"non_finite\":false,";
    char ms[32];
    std::snprintf(ms, sizeof ms, "%.3f", r.ms);
    s += "\"ms\":";
    s += ms;
    s += ',';
    number(s, "center_offset_x", dx, false);
    s += ',';
    number(s, "center_offset_y", dy, false);
    return s + "}";
}

}  // namespace exot
