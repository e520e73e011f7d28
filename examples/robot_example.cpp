// A robot's follow loop on the EXOT tracker's public API: load the model once, start a
// tracker on the target's box, then per frame
//   - state Tracking: the box is a measurement: steer by its offset (metres with a camera model);
//   - state Held:     the box is only where the target was last seen: hold still, do not steer;
//   - state Exited:   the target has left the view: stop, and wait for its return (return_event).
// Every frame is passed with its capture time, so the latency from capture to result is known.
//
// Frames come from a folder here (PNG/JPEG in name order, or the img/ folder of a TREK-150
// sequence) to keep the example self-contained; a robot passes its camera buffer instead:
// FrameView{data, width, height, stride, BGR8} with the driver's capture timestamp.
//
//   robot_example MODEL.exot FRAMES_DIR [x,y,w,h] [--skip-bad-frames]
//                 [--intrinsics fx,fy,cx,cy (--depth Z | --px-per-mm S)]
// The box defaults to FRAMES_DIR/init.txt or the first line of FRAMES_DIR/groundtruth_rect.txt.
// --skip-bad-frames: a frame file that cannot be read is reported and skipped (a camera program
// would do the same with a frame its driver marks bad) instead of ending the run.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <exot/exot.h>

namespace {

std::vector<std::string> frame_files(const std::string& dir) {
    std::vector<std::string> files;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        std::string ext = e.path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
        if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg")) files.push_back(e.path().string());
    }
    std::sort(files.begin(), files.end());
    return files;
}

std::vector<double> numbers(const std::string& s, size_t n, const char* what) {
    std::vector<double> v;
    const char* p = s.c_str();
    for (size_t i = 0; i < n; ++i) {
        char* end = nullptr;
        v.push_back(std::strtod(p, &end));
        if (end == p || !std::isfinite(v.back())) break;
        p = end;
        if (*p == ',' || *p == '\t' || *p == ' ') ++p;
    }
    if (v.size() != n || !std::isfinite(v.back())) throw std::invalid_argument(std::string(what) + ": bad value '" + s + "'");
    return v;
}

exot::api::Box parse_box(const std::string& s) {
    const std::vector<double> v = numbers(s, 4, "box x,y,w,h");
    return exot::api::Box{v[0], v[1], v[2], v[3]};
}

std::string first_line(const std::string& path) {
    std::ifstream f(path);
    std::string line;
    if (!std::getline(f, line)) return "";
    return line;
}

double now_s() {  // the same clock as TrackOutput.t_done (steady_clock)
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr,
                     "usage: %s MODEL.exot FRAMES_DIR [x,y,w,h] [--skip-bad-frames]\n"
                     "       [--intrinsics fx,fy,cx,cy (--depth Z | --px-per-mm S)]\n",
                     argv[0]);
        return 2;
    }
    try {
        std::string dir = argv[2], box_text;
        bool skip_bad = false;
        exot::api::Options options;
        for (int i = 3; i < argc; ++i) {
            const std::string a = argv[i];
            auto value = [&]() -> std::string {
                if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
                return argv[++i];
            };
            if (a == "--skip-bad-frames") {
                skip_bad = true;
            } else if (a == "--intrinsics") {
                const std::vector<double> k = numbers(value(), 4, "--intrinsics fx,fy,cx,cy");
                options.camera.fx = k[0], options.camera.fy = k[1], options.camera.cx = k[2], options.camera.cy = k[3];
            } else if (a == "--depth") {
                options.camera.depth_m = numbers(value(), 1, "--depth")[0];
            } else if (a == "--px-per-mm") {
                options.camera.px_per_mm = numbers(value(), 1, "--px-per-mm")[0];
            } else if (box_text.empty() && a.rfind("--", 0) != 0) {
                box_text = a;
            } else {
                throw std::invalid_argument("unknown argument '" + a + "'");
            }
        }
        const std::string seq = dir;
        if (std::filesystem::is_directory(dir + "/img")) dir += "/img";  // a TREK-150 sequence folder
        if (box_text.empty()) box_text = first_line(dir + "/init.txt");
        if (box_text.empty()) box_text = first_line(seq + "/groundtruth_rect.txt");
        if (box_text.empty()) throw std::runtime_error("no box given and no init.txt or groundtruth_rect.txt in " + seq);
        const std::vector<std::string> files = frame_files(dir);
        if (files.empty()) throw std::runtime_error(dir + ": no PNG/JPEG frames");

        exot::api::set_num_threads(2);
        // One model, loaded once; every tracker (one per followed object) shares it read-only.
        const std::shared_ptr<const exot::api::Model> model = exot::api::Model::load(argv[1]);
        std::printf("exot %s, %s\n", exot::api::version().c_str(), model->describe().c_str());
        exot::api::Tracker tracker(model, options);

        exot::api::Image first = exot::api::load_image(files[0]);
        tracker.init(first.view(), parse_box(box_text));
        std::printf("tracking %zu frames, exit below %.3f (moving average over %d frames)\n", files.size(),
                    tracker.exit_threshold(), tracker.exit_window());

        int exited = 0, held = 0, steered = 0, skipped = 0;
        bool stopped = false;
        std::vector<double> ms, latency;
        for (size_t i = 1; i < files.size(); ++i) {
            const double t_capture = now_s();  // a camera program passes its driver's timestamp
            exot::api::Image frame;
            try {
                frame = exot::api::load_image(files[i]);
            } catch (const std::runtime_error& e) {
                if (!skip_bad) throw;
                ++skipped;
                std::printf("skipped a frame that cannot be read: %s\n", e.what());
                continue;
            }
            const exot::api::TrackOutput out = tracker.track(frame.view(), t_capture);
            ms.push_back(out.ms);
            latency.push_back(1e3 * (out.t_done - out.t_capture));
            if (out.exit_event) {
                stopped = true;
                std::printf("frame %3d: target left the view -> stop, wait for its return\n", out.frame);
            }
            if (out.return_event) {
                stopped = false;
                std::printf("frame %3d: target back in view -> follow\n", out.frame);
            }
            switch (out.state) {
                case exot::api::TrackState::Tracking:
                    ++steered;
                    if (out.has_offset_m)
                        std::printf("frame %3d: steer dx %+8.4f dy %+8.4f m   (score avg %.3f, %.1f ms)\n", out.frame,
                                    out.offset_m_x, out.offset_m_y, out.score_avg, out.ms);
                    else
                        std::printf("frame %3d: steer dx %+7.1f dy %+7.1f px  (score avg %.3f, %.1f ms)\n", out.frame,
                                    out.center_offset_x, out.center_offset_y, out.score_avg, out.ms);
                    break;
                case exot::api::TrackState::Held:
                    ++held;
                    std::printf("frame %3d: held, last measured %d frames ago -> keep still\n", out.frame,
                                out.frames_since_measured);
                    break;
                case exot::api::TrackState::Exited:
                    ++exited;
                    break;
            }
        }
        std::sort(ms.begin(), ms.end());
        std::sort(latency.begin(), latency.end());
        std::printf("done: %zu frames tracked, %d steered, %d held, %d with the target out of view, %d skipped%s\n",
                    ms.size(), steered, held, exited, skipped, stopped ? " (stopped at the end)" : "");
        std::printf("median %.1f ms per frame, capture to result %.1f ms\n", ms.empty() ? 0.0 : ms[ms.size() / 2],
                    latency.empty() ? 0.0 : latency[latency.size() / 2]);
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "robot_example: %s\n", e.what());
        return 1;
    }
}
