#include "tracker/io/frame_source.h"

#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "tracker/io/frame_folder.h"
#include "tracker/io/image_codec.h"

namespace exot {

#if EXOT_HAVE_VIDEOIO
// tracker/io/frame_source_opencv.cpp, compiled only when OpenCV videoio is linked in.
std::unique_ptr<FrameSource> open_opencv_video(const std::string& path);
std::unique_ptr<FrameSource> open_opencv_camera(const CameraOptions& options);
#endif

namespace {

class FolderSource : public FrameSource {
public:
    explicit FolderSource(const std::string& dir) : dir_(dir), paths_(list_frames(dir)) {}

    bool next(Image& out, std::string* name) override {
        if (next_ >= paths_.size()) return false;
        const std::string& path = paths_[next_++];
        if (name) *name = std::filesystem::path(path).filename().string();
        try {
            out = load_image(path);  // its errors name the file
        } catch (const std::runtime_error& e) {
            throw FrameReadError(e.what());  // the next file may well be readable
        }
        return true;
    }

    std::string describe() const override {
        return "folder " + dir_ + " (" + std::to_string(paths_.size()) + " frames)";
    }

    std::string folder() const override { return dir_; }

private:
    std::string dir_;
    std::vector<std::string> paths_;
    size_t next_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> open_folder_source(const std::string& dir) {
    return std::make_unique<FolderSource>(dir);
}

bool video_files_supported() {
#if EXOT_HAVE_VIDEOIO
    return true;
#else
    return false;
#endif
}

std::unique_ptr<FrameSource> open_video_source(const std::string& path) {
#if EXOT_HAVE_VIDEOIO
    return open_opencv_video(path);
#else
    throw std::runtime_error(path + ": video files need the dynamic build (OpenCV videoio); "
                             "this binary reads folders of PNG/JPEG frames and V4L2 cameras");
#endif
}

std::string camera_device_path(const std::string& d) {
    if (d.empty()) throw std::invalid_argument("camera: give a device path or a number N for /dev/videoN");
    if (d.find_first_not_of("0123456789") == std::string::npos) {
        if (d.size() > 6) throw std::invalid_argument("camera number '" + d + "' is too large");
        return "/dev/video" + d;
    }
    if (d[0] == '-') throw std::invalid_argument("camera number must be >= 0 (got " + d + ")");
    return d;
}

std::unique_ptr<FrameSource> open_camera_source(const CameraOptions& options) {
#if EXOT_HAVE_VIDEOIO
    try {
        return open_v4l2_camera(options);
    } catch (const std::runtime_error& e) {
        // Pixel formats other than MJPEG/YUYV: OpenCV converts them (no latest-frame drop count).
        if (std::string(e.what()).find("offers neither MJPEG nor YUYV") == std::string::npos) throw;
        return open_opencv_camera(options);
    }
#else
    return open_v4l2_camera(options);
#endif
}

namespace {
CameraOptions camera_number(int index, int width, int height) {
    if (index < 0) throw std::invalid_argument("camera index must be >= 0 (got " + std::to_string(index) + ")");
    CameraOptions o;
    o.device = std::to_string(index);
    o.width = width;
    o.height = height;
    return o;
}
}  // namespace

std::unique_ptr<FrameSource> open_camera_source(int index, int width, int height) {
    return open_camera_source(camera_number(index, width, height));
}

std::unique_ptr<FrameSource> open_v4l2_camera(int index, int width, int height) {
    return open_v4l2_camera(camera_number(index, width, height));
}

std::unique_ptr<FrameSource> make_frame_source(const std::string& frames_or_video, int camera) {
    if (camera >= 0) {
        if (!frames_or_video.empty())
            throw std::invalid_argument("give either a frame folder / video or a camera, not both");
        return open_camera_source(camera);
    }
    if (frames_or_video.empty()) throw std::invalid_argument("no frame source: give a folder, a video file or a camera");
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status st = fs::status(frames_or_video, ec);
    if (ec || !fs::exists(st)) throw std::runtime_error(frames_or_video + ": no such folder or video file");
    if (fs::is_directory(st)) return open_folder_source(frames_or_video);
    if (!fs::is_regular_file(st)) throw std::runtime_error(frames_or_video + ": neither a folder nor a video file");
    return open_video_source(frames_or_video);
}

}  // namespace exot
