#include "tracker/io/results_table.h"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace exot {

ResultsWriter::ResultsWriter(const std::string& path) : path_(path) {
    f_ = std::fopen(path.c_str(), "w");
    if (!f_) throw std::runtime_error(path + ": cannot create: " + std::strerror(errno));
    std::fprintf(f_, "frame\tx\ty\tw\th\tconf\tscore\tscore_perturbed\tscore_avg\texit\tms\n");
}

ResultsWriter::~ResultsWriter() {
    if (f_) std::fclose(f_);
}

void ResultsWriter::write(const FrameResult& r) {
    // %.9g keeps float32 values round-trip exact; boxes are doubles (%.17g).
    std::fprintf(f_, "%d\t%.17g\t%.17g\t%.17g\t%.17g\t%.9g\t%.9g\t%.9g\t%.9g\t%d\t%.3f\n", r.frame, r.box.x, r.box.y,
                 r.box.w, r.box.h, r.conf, r.score, r.score_perturbed, r.score_avg, r.exit ? 1 : 0, r.ms);
    if (std::fflush(f_) != 0) throw std::runtime_error(path_ + ": write failed: " + std::strerror(errno));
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
