#include "tracker/io/reference_replay.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace exot {

ReferenceReplay::ReferenceReplay(const std::string& path) : path_(path), table_(read_reference_table(path)) {}

FrameResult ReferenceReplay::track(TrackingLoop& tracker, const Image& image, size_t frame) {
    const ReferenceTable& ref = table_;
    const size_t k = frame - 1;
    if (static_cast<size_t>(ref.at(k, "frame")) != frame)
        throw std::runtime_error(path_ + ": row " + std::to_string(k + 1) + " is not frame " + std::to_string(frame));
    const Box state{ref.at(k, "crop_x"), ref.at(k, "crop_y"), ref.at(k, "crop_w"), ref.at(k, "crop_h")};
    const FrameResult r = tracker.track_from(image, state, ref.at(k, "template_updated") != 0);
    const double crop = tracker.network().config().search_size / ref.at(k, "resize_factor");
    const double be = std::max({std::fabs(r.box.x - ref.at(k, "x")), std::fabs(r.box.y - ref.at(k, "y")),
                                std::fabs(r.box.w - ref.at(k, "w")), std::fabs(r.box.h - ref.at(k, "h"))}) /
                      crop;
    const double ce = std::fabs(r.conf - ref.at(k, "conf_score"));
    const double se = std::fabs(r.f_max - ref.at(k, "f_max")) / std::max(1.0, std::fabs(ref.at(k, "f_max")));
    ++stats_.frames;
    stats_.agree += be <= 2e-4 && ce <= 1e-4 && se <= 1e-4;
    stats_.box_err = std::max(stats_.box_err, be);
    stats_.conf_err = std::max(stats_.conf_err, ce);
    stats_.score_err = std::max(stats_.score_err, se);
    return r;
}

}  // namespace exot
