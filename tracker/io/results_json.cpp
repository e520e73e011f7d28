#include "tracker/io/results_json.h"

#include "tracker/io/json_writer.h"

#include <cstdio>
#include <cstdlib>

namespace exot {

namespace {

void member(std::string& out, const char* key, const std::string& json) {
    if (out.back() != '{') out += ',';
    out += '"';
    out += key;
    out += "\":";
    out += json;
}

std::string time_json(double seconds) {
    // Microseconds: what the clocks resolve; a fixed format keeps Unix times out of exponent form.
    if (!std::isfinite(seconds)) return "null";
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.6f", seconds);
    return buf;
}

std::string ms_json(double ms) {
    if (!std::isfinite(ms)) return "null";
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.3f", ms);
    return json_shortest(std::strtod(buf, nullptr));
}

}  // namespace

std::string format_json_line(const FrameResult& r, const std::string& name, const FrameRecordContext& ctx) {
    std::string s = "{";
    member(s, "frame", std::to_string(r.frame));
    member(s, "name", json_string(name));
    member(s, "state", json_string(track_state_name(r.state)));
    member(s, "frames_since_measured", std::to_string(r.frames_since_measured));
    std::string box = "{";
    member(box, "x", json_shortest(r.box.x));
    member(box, "y", json_shortest(r.box.y));
    member(box, "w", json_shortest(r.box.w));
    member(box, "h", json_shortest(r.box.h));
    member(s, "box", box + "}");
    const bool scored = r.frame > 0;  // the initialisation frame is given, not scored
    member(s, "conf", scored ? json_shortest(r.conf) : "null");
    member(s, "score", scored ? json_shortest(r.score) : "null");
    member(s, "score_perturbed", scored ? json_shortest(r.score_perturbed) : "null");
    member(s, "score_avg", scored ? json_shortest(r.score_avg) : "null");
    member(s, "exit", r.exit ? "true" : "false");
    member(s, "non_finite", r.non_finite ? "true" : "false");
    member(s, "width", std::to_string(r.width));
    member(s, "height", std::to_string(r.height));
    member(s, "t_capture", time_json(ctx.t_capture));
    member(s, "t_done", time_json(ctx.t_done));
    member(s, "t_done_wall", time_json(ctx.t_done_wall));
    member(s, "ms", ms_json(std::isfinite(ctx.ms_total) ? ctx.ms_total : r.ms));
    member(s, "ms_read", ms_json(ctx.ms_read));
    member(s, "ms_network", ms_json(r.ms));
    double dx = 0, dy = 0;
    center_offset(r.box, r.width, r.height, &dx, &dy);
    member(s, "center_offset_x", r.measured() ? json_shortest(dx) : "null");
    member(s, "center_offset_y", r.measured() ? json_shortest(dy) : "null");
    if (ctx.camera && ctx.camera->enabled()) {
        if (r.measured()) {
            double mx = 0, my = 0;
            metric_offset(r.box, *ctx.camera, &mx, &my);
            std::string m = "{";
            member(m, "x", json_shortest(mx));
            member(m, "y", json_shortest(my));
            member(s, "offset_m", m + "}");
        } else {
            member(s, "offset_m", "null");
        }
    }
    return s + "}";
}

std::string format_edge_event(const FrameResult& r, const std::string& name, const FrameRecordContext& ctx) {
    if (!r.exit_event && !r.return_event) return "";
    std::string s = "{";
    member(s, "event", r.exit_event ? "\"exit\"" : "\"return\"");
    member(s, "frame", std::to_string(r.frame));
    member(s, "name", json_string(name));
    member(s, "t_capture", time_json(ctx.t_capture));
    member(s, "score_avg", json_shortest(r.score_avg));
    return s + "}";
}

std::string format_event(const std::string& kind, const std::string& message, const std::string& extra_members) {
    std::string s = "{";
    member(s, "event", json_string(kind));
    if (!message.empty()) member(s, "message", json_string(message));
    if (!extra_members.empty()) s += "," + extra_members;
    return s + "}";
}

}  // namespace exot
