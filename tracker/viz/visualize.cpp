#include "tracker/viz/visualize.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "tracker/viz/bitmap_font.h"
#include "tracker/io/png_writer.h"
#include "tracker/viz/raster.h"
#include "tracker/io/video_writer.h"

namespace exot {

namespace {

const Rgb kInView{40, 220, 60}, kHeld{255, 150, 20}, kExited{235, 40, 40}, kTruth{250, 220, 40};
const Rgb kPanelText{255, 255, 255}, kPanel{0, 0, 0};

std::string number(const char* label, double v) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%s %.3f", label, v);
    return buf;
}

}  // namespace

void annotate_frame(Image& frame, const FrameResult& r, const Box* ground_truth, double threshold) {
    if (frame.empty()) return;
    const int scale = std::max(1, std::min(frame.width, frame.height) / 360);
    if (ground_truth && box_present(*ground_truth)) draw_box(frame, *ground_truth, kTruth, scale);
    const Rgb box_colour = r.state == TrackState::Exited ? kExited : r.state == TrackState::Held ? kHeld : kInView;
    if (r.measured()) {
        draw_box(frame, r.box, box_colour, 2 * scale);
    } else {
        // Not a measurement: where the target was last seen, dashed and labelled so.
        draw_dashed_box(frame, r.box, box_colour, 2 * scale, 4 * scale);
        const int lx = static_cast<int>(std::max(0.0, r.box.x));
        const int ly = static_cast<int>(std::max(0.0, r.box.y + r.box.h + scale));
        draw_label(frame, lx, std::min(ly, frame.height - text_height(scale)), "LAST SEEN", box_colour, kPanel, scale);
    }

    std::string head = "FRAME " + std::to_string(r.frame);
    if (r.frame == 0) head += "  INIT";
    else head += r.state == TrackState::Exited ? "  EXIT" : r.state == TrackState::Held ? "  HELD" : "  IN VIEW";
    std::string avg = number("AVG", r.score_avg);
    if (std::isfinite(threshold)) avg += "  " + number("PHI", threshold);
    const std::string lines[3] = {head, number("CONF", r.conf) + "  " + avg,
                                  number("SCORE", r.score) + "  " + number("PERT", r.score_perturbed)};
    const int n = r.frame == 0 ? 1 : 3;  // the initialisation frame has no scores
    int y = 2 * scale;
    for (int i = 0; i < n; ++i) {
        draw_label(frame, 2 * scale, y, lines[i], i == 0 ? box_colour : kPanelText, kPanel, scale);
        y += text_height(scale) + scale;
    }
}

Visualizer::Visualizer(const std::string& out, double fps) : out_(out), fps_(fps > 0 ? fps : 30.0) {
    namespace fs = std::filesystem;
    if (out.empty()) throw std::invalid_argument("--visualize needs an output folder or .mp4/.avi file");
    video_out_ = is_video_file_name(out);
    if (video_out_) {
        fs::path p(out);
        plot_path_ = (p.parent_path() / (p.stem().string() + "_exit_plot.png")).string();
        // The writer opens on the first frame, when the size is known; fail early on a bad folder.
        std::error_code ec;
        const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
        if (!fs::is_directory(dir, ec)) throw std::runtime_error(out + ": folder " + dir.string() + " does not exist");
        if (!video_output_supported())
            throw std::runtime_error(out + ": video output needs the dynamic build (OpenCV videoio); "
                                     "give a folder to write PNG frames instead");
    } else {
        std::error_code ec;
        fs::create_directories(out, ec);
        if (!fs::is_directory(out, ec)) throw std::runtime_error(out + ": cannot create the output folder");
        plot_path_ = (fs::path(out) / "exit_plot.png").string();
    }
}

Visualizer::~Visualizer() = default;

void Visualizer::add(const Image& frame, const FrameResult& r, const Box* ground_truth, double threshold) {
    Image im = frame;
    annotate_frame(im, r, ground_truth, threshold);
    if (video_out_) {
        if (!video_) video_ = open_video_writer(out_, im.width, im.height, fps_);
        video_->write(im);
    } else {
        char name[32];
        std::snprintf(name, sizeof name, "frame_%06ld.png", pictures_++);
        write_png((std::filesystem::path(out_) / name).string(), im);
    }
    if (r.frame == 0) return;
    plot_.frame.push_back(r.frame);
    plot_.score_perturbed.push_back(r.score_perturbed);
    plot_.score_avg.push_back(r.score_avg);
    plot_.exit.push_back(r.exit);
    plot_.present.push_back(ground_truth ? (box_present(*ground_truth) ? 1 : 0) : -1);
    any_ground_truth_ = any_ground_truth_ || ground_truth;
}

std::string Visualizer::finish(double threshold) {
    if (video_) video_->close();
    ExitPlotData d = plot_;
    if (!any_ground_truth_) d.present.clear();
    d.threshold = threshold;
    write_png(plot_path_, render_exit_plot(d));
    return plot_path_;
}

}  // namespace exot
