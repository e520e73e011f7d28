// `exot track --replay REF.tsv`: every frame after the initialisation is tracked from the
// search state and template decision the reference recorded for it (crop_x..crop_h,
// template_updated), so one frame's difference does not carry over to the next, and its box,
// confidence and exit score are compared with the reference's.
#pragma once

#include <string>

#include "tracker/core/tracking_loop.h"
#include "tracker/io/reference_table.h"

namespace exot {

// Agreement with the reference: box within 2e-4 of the crop size, conf and score within 1e-4.
struct ReplayStats {
    int frames = 0, agree = 0;
    double box_err = 0, conf_err = 0, score_err = 0;  // worst, box in units of the crop size
};

class ReferenceReplay {
public:
    // Reads the reference table (throws as read_reference_table).
    explicit ReferenceReplay(const std::string& path);

    // Whether the reference has a row for frame `frame` (row k holds frame k + 1).
    bool has_frame(size_t frame) const { return frame >= 1 && frame - 1 < table_.rows.size(); }

    // Tracks `image` as frame `frame` from the reference's state and records the differences.
    // Throws std::runtime_error when the row is for another frame.
    FrameResult track(TrackingLoop& tracker, const Image& image, size_t frame);

    const ReplayStats& stats() const { return stats_; }

private:
    std::string path_;
    ReferenceTable table_;
    ReplayStats stats_;
};

}  // namespace exot
