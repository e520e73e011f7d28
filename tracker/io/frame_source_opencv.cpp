// Video files and cameras through OpenCV videoio. Compiled only in the dynamic build when
// videoio is found (the static build cannot link it from Debian's packages; see
// frame_source_v4l2.cpp for its camera path). Nothing else in the project includes OpenCV.
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <thread>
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
std::unique_ptr<FrameSource> open_opencv_camera(const CameraOptions& options);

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
            if (count_ > 0 && index_ + 1 < count_) {
                ++index_;  // skip it; the next read starts after it
                throw FrameReadError(label + ": frame cannot be decoded (the video says it has " +
                                     std::to_string(count_) + " frames)");
            }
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

// In latest-frame mode a thread reads the camera continuously and keeps only the newest frame;
// next() takes it (a frame replaced before it was taken counts as dropped).
class OpenCvCamera : public FrameSource {
public:
    explicit OpenCvCamera(const CameraOptions& o) : dev_(camera_device_path(o.device)), latest_(o.latest) {
        name_ = "camera " + o.device;
        {
            QuietOpenCvLog quiet;
            cap_.open(dev_, cv::CAP_V4L2);
        }
        if (!cap_.isOpened())
            throw std::runtime_error(name_ + ": cannot open " + dev_ +
                                     " (missing, busy, or no permission: is the user in the 'video' group?)");
        // MJPEG keeps USB bandwidth low enough for full frame rates; the driver may refuse it.
        cap_.set(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'));
        cap_.set(cv::CAP_PROP_FRAME_WIDTH, o.width);
        cap_.set(cv::CAP_PROP_FRAME_HEIGHT, o.height);
        if (o.fps > 0) cap_.set(cv::CAP_PROP_FPS, o.fps);
        // Read once here: the capture is the reader thread's from now on.
        backend_ = cap_.getBackendName();
        width_ = static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_WIDTH));
        height_ = static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_HEIGHT));
        fps_ = cap_.get(cv::CAP_PROP_FPS);
        if (latest_) reader_ = std::thread([this] { read_loop(); });
    }

    ~OpenCvCamera() override {
        {
            std::lock_guard<std::mutex> lock(mu_);
            stop_ = true;
        }
        if (reader_.joinable()) reader_.join();
    }

    bool next(Image& out, std::string* name) override {
        const std::string label = name_ + "#" + std::to_string(count_++);
        if (name) *name = label;
        cv::Mat m;
        bool ok = false;
        if (latest_) {
            std::unique_lock<std::mutex> lock(mu_);
            if (!cv_.wait_for(lock, std::chrono::seconds(5), [&] { return fresh_ || failed_; }))
                throw std::runtime_error(label + ": the camera delivered no frame within 5 s");
            if (failed_ && !fresh_) throw std::runtime_error(label + ": the camera stopped delivering frames");
            m = std::move(newest_);
            ok = fresh_ && !newest_bad_;
            fresh_ = false;
            capture_time_ = newest_time_;
        } else {
            ok = cap_.read(m);
            capture_time_ = NAN;
        }
        if (!ok || m.empty()) throw FrameReadError(label + ": frame cannot be read from the camera");
        try {
            out = image_from_mat(m, label);
        } catch (const std::runtime_error& e) {
            throw FrameReadError(e.what());
        }
        return true;
    }

    std::string describe() const override {
        return "camera " + dev_ + " (OpenCV " + backend_ + ", " + std::to_string(width_) + "x" +
               std::to_string(height_) + (latest_ ? ", latest frame)" : ", every frame)");
    }

    bool live() const override { return true; }
    double capture_time() const override { return capture_time_; }
    long dropped() const override {
        std::lock_guard<std::mutex> lock(mu_);
        return dropped_;
    }

    double fps() const override { return fps_ > 0 ? fps_ : 0; }

private:
    void read_loop() {
        int failures = 0;
        for (;;) {
            cv::Mat m;
            const bool ok = cap_.read(m) && !m.empty();
            const double t = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
            std::lock_guard<std::mutex> lock(mu_);
            if (stop_) return;
            failures = ok ? 0 : failures + 1;
            if (failures > 50) {  // the device is gone, not one bad frame
                failed_ = true;
                cv_.notify_all();
                return;
            }
            if (fresh_) ++dropped_;
            newest_ = std::move(m);
            newest_bad_ = !ok;
            newest_time_ = t;
            fresh_ = true;
            cv_.notify_all();
        }
    }

    std::string dev_, name_, backend_;
    bool latest_;
    int width_ = 0, height_ = 0;
    double fps_ = 0;
    cv::VideoCapture cap_;
    long count_ = 0;
    double capture_time_ = NAN;
    std::thread reader_;
    mutable std::mutex mu_;
    std::condition_variable cv_;
    cv::Mat newest_;
    bool fresh_ = false, newest_bad_ = false, failed_ = false, stop_ = false;
    double newest_time_ = NAN;
    long dropped_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> open_opencv_video(const std::string& path) {
    return std::make_unique<OpenCvVideo>(path);
}

std::unique_ptr<FrameSource> open_opencv_camera(const CameraOptions& options) {
    return std::make_unique<OpenCvCamera>(options);
}

}  // namespace exot
