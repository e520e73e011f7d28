// Video files and cameras through OpenCV videoio. Compiled only in the dynamic build when
// videoio is found (the static build cannot link it from Debian's packages; see
// frame_source_v4l2.cpp for its camera path). Nothing else in the project includes OpenCV.
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>

#include "tracker/io/frame_source.h"
#include "tracker/io/opencv_image.h"

namespace exot {

std::unique_ptr<FrameSource> open_opencv_video(const std::string& path);
std::unique_ptr<FrameSource> open_opencv_camera(int index, int width, int height);

namespace {

// OpenCV logs its own warnings while probing backends; ours are clearer and say what to do.
class QuietOpenCvLog {
public:
    QuietOpenCvLog() : prev_(cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT)) {}
    ~QuietOpenCvLog() { cv::utils::logging::setLogLevel(prev_); }

private:
    cv::utils::logging::LogLevel prev_;
};

class OpenCvVideo : public FrameSource {
public:
    explicit OpenCvVideo(const std::string& path) : path_(path) {
        namespace fs = std::filesystem;
        std::error_code ec;
        if (!fs::is_regular_file(path, ec)) throw std::runtime_error(path + ": video file not found");
        if (fs::file_size(path, ec) == 0 || ec) throw std::runtime_error(path + ": video file is empty");
        // FFmpeg reads the usual containers; OpenCV's own reader covers MJPEG AVI without it.
        // GStreamer is never asked: probing it on a file it cannot read leaves pipelines
        // behind that crash later.
        {
            QuietOpenCvLog quiet;
            for (int api : {int(cv::CAP_FFMPEG), int(cv::CAP_OPENCV_MJPEG)})
                if (cv::videoio_registry::hasBackend(cv::VideoCaptureAPIs(api)) && cap_.open(path, api)) break;
        }
        if (!cap_.isOpened())
            throw std::runtime_error(path + ": cannot open as a video (neither FFmpeg nor OpenCV's MJPEG reader "
                                     "can read it)");
        count_ = static_cast<long>(cap_.get(cv::CAP_PROP_FRAME_COUNT));
        fps_ = cap_.get(cv::CAP_PROP_FPS);
        // The same pixel limit as image files, from the container before any frame is decoded.
        const double w = cap_.get(cv::CAP_PROP_FRAME_WIDTH), h = cap_.get(cv::CAP_PROP_FRAME_HEIGHT);
        if (w > 0 && h > 0 && !frame_size_ok(static_cast<long long>(w), static_cast<long long>(h)))
            throw std::runtime_error(path + ": video frames are " + std::to_string(static_cast<long long>(w)) + "x" +
                                     std::to_string(static_cast<long long>(h)) + ", more than the " +
                                     std::to_string(kMaxFramePixels) + " pixels a frame may have");
        // Read ahead so an empty or undecodable video fails here, before any model is loaded.
        if (!cap_.read(pending_) || pending_.empty())
            throw std::runtime_error(path + ": video has no frames that can be decoded");
        have_pending_ = true;
    }

    bool next(Image& out, std::string* name) override {
        const std::string label = path_ + "#" + std::to_string(index_);
        if (have_pending_) {
            have_pending_ = false;
        } else if (!cap_.read(pending_) || pending_.empty()) {
            // The container's count is exact for the usual formats; stopping more than one frame
            // short of it means a frame failed to decode, not the end of the file.
            if (count_ > 0 && index_ + 1 < count_)
                throw std::runtime_error(label + ": frame cannot be decoded (the video says it has " +
                                         std::to_string(count_) + " frames)");
            return false;
        }
        out = image_from_mat(pending_, label);
        if (name) *name = std::filesystem::path(path_).filename().string() + "#" + std::to_string(index_);
        ++index_;
        return true;
    }

    std::string describe() const override {
        std::string s = "video " + path_ + " (" + cap_.getBackendName();
        if (count_ > 0) s += ", " + std::to_string(count_) + " frames";
        if (fps_ > 0) s += ", " + std::to_string(static_cast<int>(fps_ + 0.5)) + " fps";
        return s + ")";
    }

    double fps() const override { return fps_ > 0 ? fps_ : 0; }

private:
    std::string path_;
    cv::VideoCapture cap_;
    cv::Mat pending_;
    bool have_pending_ = false;
    long count_ = 0, index_ = 0;
    double fps_ = 0;
};

class OpenCvCamera : public FrameSource {
public:
    OpenCvCamera(int index, int width, int height) : index_(index) {
        const std::string dev = "/dev/video" + std::to_string(index);
        {
            QuietOpenCvLog quiet;
            cap_.open(index, cv::CAP_V4L2);
        }
        if (!cap_.isOpened())
            throw std::runtime_error("camera " + std::to_string(index) + ": cannot open " + dev +
                                     " (missing, busy, or no permission: is the user in the 'video' group?)");
        // MJPEG keeps USB bandwidth low enough for full frame rates; the driver may refuse it.
        cap_.set(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'));
        cap_.set(cv::CAP_PROP_FRAME_WIDTH, width);
        cap_.set(cv::CAP_PROP_FRAME_HEIGHT, height);
    }

    bool next(Image& out, std::string* name) override {
        const std::string label = "camera " + std::to_string(index_) + "#" + std::to_string(count_);
        cv::Mat m;
        if (!cap_.read(m) || m.empty()) throw std::runtime_error(label + ": frame cannot be read from the camera");
        out = image_from_mat(m, label);
        if (name) *name = label;
        ++count_;
        return true;
    }

    std::string describe() const override {
        return "camera /dev/video" + std::to_string(index_) + " (OpenCV " + cap_.getBackendName() + ", " +
               std::to_string(static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_WIDTH))) + "x" +
               std::to_string(static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_HEIGHT))) + ")";
    }

    bool live() const override { return true; }

    double fps() const override {
        const double f = cap_.get(cv::CAP_PROP_FPS);
        return f > 0 ? f : 0;
    }

private:
    int index_;
    cv::VideoCapture cap_;
    long count_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> open_opencv_video(const std::string& path) {
    return std::make_unique<OpenCvVideo>(path);
}

std::unique_ptr<FrameSource> open_opencv_camera(int index, int width, int height) {
    return std::make_unique<OpenCvCamera>(index, width, height);
}

}  // namespace exot
