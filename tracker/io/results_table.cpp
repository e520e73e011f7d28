#include "tracker/io/results_table.h"

#include <cstdio>
#include <stdexcept>

namespace exot {

ResultsWriter::ResultsWriter(const std::string& path) : file_(path) {
    file_.write("frame\tx\ty\tw\th\tconf\tscore\tscore_perturbed\tscore_avg\texit\tms\n");
}

void ResultsWriter::write(const FrameResult& r) {
    // %.9g keeps float32 values round-trip exact; boxes are doubles (%.17g).
    char row[512];
    const int n = std::snprintf(row, sizeof row, "%d\t%.17g\t%.17g\t%.17g\t%.17g\t%.9g\t%.9g\t%.9g\t%.9g\t%d\t%.3f\n", r.frame,
                                r.box.x, r.box.y, r.box.w, r.box.h, r.conf, r.score, r.score_perturbed, r.score_avg,
                                r.exit ? 1 : 0, r.ms);
    if (n < 0 || n >= static_cast<int>(sizeof row)) throw std::runtime_error(file_.path() + ": row too long");
    file_.write(row, static_cast<size_t>(n));
}

const char* frame_table_header() {
    return "frame        x        y        w        h    conf    score  score_p  avg    exit      ms";
}

std::string format_frame_line(const FrameResult& r) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "%5d %8.1f %8.1f %8.1f %8.1f  %6.3f %8.3f %8.3f %6.3f  %4s %7.1f", r.frame, r.box.x,
                  r.box.y, r.box.w, r.box.h, r.conf, r.score, r.score_perturbed, r.score_avg, r.exit ? "EXIT" : "-",
                  r.ms);
    return buf;
}

}  // namespace exot
