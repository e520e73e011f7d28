// `exot track --visualize OUT`: every frame annotated with the tracker's box and its scores,
// written as PNG frames into a folder or as one video, plus the exit plot
// (tracker/viz/exit_plot.h). A measured box is solid green; a box that is not a measurement is
// dashed and labelled LAST SEEN: orange while held (score below the threshold), red once the
// tracker says the target has exited.
#pragma once

#include <cmath>
#include <memory>
#include <string>

#include "tracker/viz/exit_plot.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/core/image.h"

namespace exot {

class VideoWriter;

// Draws the box and a score panel (with the exit threshold `threshold`; NaN: not shown) into
// `frame`; `ground_truth` (optional) as a thin yellow box.
void annotate_frame(Image& frame, const FrameResult& r, const Box* ground_truth, double threshold = NAN);

class Visualizer {
public:
    // OUT ending in .mp4 / .avi: one video (dynamic build only), the plot beside it as
    // OUT-without-extension + "_exit_plot.png". Anything else: a folder (created when missing)
    // receiving frame_NNNNNN.png and exit_plot.png. Throws std::runtime_error when the output
    // cannot be created.
    Visualizer(const std::string& out, double fps);
    ~Visualizer();
    Visualizer(const Visualizer&) = delete;
    Visualizer& operator=(const Visualizer&) = delete;

    // Annotates a copy of `frame` and writes it; records the scores for the plot (the
    // initialisation frame has no scores and is left out of the plot).
    // Frames are numbered in the order given (frame_000000.png, ...), so a re-initialised run
    // does not overwrite its earlier pictures.
    void add(const Image& frame, const FrameResult& r, const Box* ground_truth, double threshold = NAN);

    // Writes the exit plot with the given threshold and closes the video; returns the plot's path.
    std::string finish(double threshold);

    bool to_video() const { return video_ != nullptr; }

private:
    std::string out_, plot_path_;
    double fps_;
    std::unique_ptr<VideoWriter> video_;
    bool video_out_ = false, any_ground_truth_ = false;
    ExitPlotData plot_;
    long pictures_ = 0;
};

}  // namespace exot
