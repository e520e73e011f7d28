#include "tracker/io/results_table.h"

#include <cstdio>
#include <stdexcept>

#include "tracker/io/json_writer.h"

namespace exot {

ResultsWriter::ResultsWriter(const std::string& path) : file_(path) {
    file_.write("frame\tx\ty\tw\th\tconf\tscore\tscore_perturbed\tscore_avg\texit\tstate\tframes_since_measured\tms\n");
}

void ResultsWriter::write(const FrameResult& r) {
    // The shortest decimals that read back exactly; the initialisation frame has no scores (nan).
    const bool scored = r.frame > 0;
    auto score = [&](float v) { return scored ? shortest_text(v) : std::string("nan"); };
    char row[1024];
    const int n = std::snprintf(row, sizeof row, "%d\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%d\t%s\t%d\t%.3f\n", r.frame,
                                shortest_text(r.box.x).c_str(), shortest_text(r.box.y).c_str(),
                                shortest_text(r.box.w).c_str(), shortest_text(r.box.h).c_str(), score(r.conf).c_str(),
                                score(r.score).c_str(), score(r.score_perturbed).c_str(), score(r.score_avg).c_str(),
                                r.exit ? 1 : 0, track_state_name(r.state), r.frames_since_measured, r.ms);
    if (n < 0 || n >= static_cast<int>(sizeof row)) throw std::runtime_error(file_.path() + ": row too long");
    file_.write(row, static_cast<size_t>(n));
}

const char* frame_table_header() {
    return "frame        x        y        w        h    conf    score  score_p  avg    exit  state      ms";
}

std::string format_frame_line(const FrameResult& r) {
    char buf[256];
    if (r.frame == 0) {  // given, not scored
        std::snprintf(buf, sizeof buf, "%5d %8.1f %8.1f %8.1f %8.1f  %6s %8s %8s %6s  %4s %-8s %7.1f", r.frame, r.box.x,
                      r.box.y, r.box.w, r.box.h, "-", "-", "-", "-", "-", "init", r.ms);
        return buf;
    }
    std::snprintf(buf, sizeof buf, "%5d %8.1f %8.1f %8.1f %8.1f  %6.3f %8.3f %8.3f %6.3f  %4s %-8s %7.1f", r.frame,
                  r.box.x, r.box.y, r.box.w, r.box.h, r.conf, r.score, r.score_perturbed, r.score_avg,
                  r.exit ? "EXIT" : "-", track_state_name(r.state), r.ms);
    return buf;
}

}  // namespace exot
