#include "tracker/io/results_json.h"

#include "tracker/io/json_writer.h"

#include <cstdio>

namespace exot {

namespace {

// %.17g / %.9g keep doubles / floats round-trip exact, as in results.tsv.
void number(std::string& out, const char* key, double v, bool is_float) {
    out += '"';
    out += key;
    out += "\":";
    out += json_number(v, is_float ? 9 : 17);
}

}  // namespace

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
