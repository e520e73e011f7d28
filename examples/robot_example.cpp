// A robot's follow loop on the EXOT tracker's public API: load the model once, start a
// tracker on the target's box, then per frame steer towards the box centre while the target
// is in view and stop when the tracker says it has left.
//
// Frames come from a folder here (PNG/JPEG in name order) to keep the example self-contained;
// a robot passes its camera buffer instead: FrameView{data, width, height, stride, BGR8}.
//
//   robot_example MODEL.exot FRAMES_DIR [x,y,w,h]     (box default: FRAMES_DIR/init.txt)
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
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

exot::api::Box parse_box(const std::string& s) {
    exot::api::Box b;
    if (std::sscanf(s.c_str(), "%lf,%lf,%lf,%lf", &b.x, &b.y, &b.w, &b.h) != 4)
        throw std::invalid_argument("box must be x,y,w,h, got '" + s + "'");
    return b;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: %s MODEL.exot FRAMES_DIR [x,y,w,h]\n", argv[0]);
        return 2;
    }
    try {
        const std::string dir = argv[2];
        std::string box_text;
        if (argc > 3) {
            box_text = argv[3];
        } else {
            std::ifstream init(dir + "/init.txt");
            if (!std::getline(init, box_text)) throw std::runtime_error("no box given and no " + dir + "/init.txt");
        }
        const std::vector<std::string> files = frame_files(dir);
        if (files.empty()) throw std::runtime_error(dir + ": no PNG/JPEG frames");

        exot::api::set_num_threads(2);
        // One model, loaded once; every tracker (one per followed object) shares it read-only.
        const std::shared_ptr<const exot::api::Model> model = exot::api::Model::load(argv[1]);
        std::printf("exot %s, %s\n", exot::api::version().c_str(), model->describe().c_str());
        exot::api::Tracker tracker(model);

        exot::api::Image first = exot::api::load_image(files[0]);
        tracker.init(first.view(), parse_box(box_text));
        std::printf("tracking %zu frames, exit below %.3f (moving average over %d frames)\n", files.size(),
                    tracker.exit_threshold(), tracker.exit_window());

        int exits = 0;
        bool following = true;
        std::vector<double> ms;
        for (size_t i = 1; i < files.size(); ++i) {
            const exot::api::Image frame = exot::api::load_image(files[i]);
            const exot::api::TrackOutput out = tracker.track(frame.view());
            ms.push_back(out.ms);
            if (out.exit) {
                ++exits;
                if (following) std::printf("frame %3d: target left the view -> stop\n", out.frame);
                following = false;
            } else {
                if (!following) std::printf("frame %3d: target back in view -> follow\n", out.frame);
                following = true;
                std::printf("frame %3d: steer dx %+7.1f dy %+7.1f px  (score avg %.3f, %.1f ms)\n", out.frame,
                            out.center_offset_x, out.center_offset_y, out.score_avg, out.ms);
            }
        }
        std::sort(ms.begin(), ms.end());
        std::printf("done: %zu frames tracked, %d with the target out of view, median %.1f ms per frame\n",
                    ms.size(), exits, ms.empty() ? 0.0 : ms[ms.size() / 2]);
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "robot_example: %s\n", e.what());
        return 1;
    }
}
