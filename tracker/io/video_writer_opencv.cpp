// The video encoder behind open_video_writer, through OpenCV videoio (dynamic build only).
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>

#include "tracker/io/opencv_image.h"
#include "tracker/io/video_writer.h"

namespace exot {

std::unique_ptr<VideoWriter> open_opencv_video_writer(const std::string& path, int width, int height, double fps);

namespace {

class OpenCvVideoWriter : public VideoWriter {
public:
    OpenCvVideoWriter(const std::string& path, int width, int height, double fps)
        : path_(path), width_(width), height_(height) {
        const char last = path.back();
        const bool avi = last == 'i' || last == 'I';
        const int fourcc = avi ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G') : cv::VideoWriter::fourcc('m', 'p', '4', 'v');
        const auto prev = cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
        // As for reading: FFmpeg, or OpenCV's own MJPEG AVI writer; never GStreamer.
        for (int api : {int(cv::CAP_FFMPEG), int(cv::CAP_OPENCV_MJPEG)}) {
            if (api == cv::CAP_OPENCV_MJPEG && !avi) continue;
            if (cv::videoio_registry::hasBackend(cv::VideoCaptureAPIs(api)) &&
                writer_.open(path, api, fourcc, fps, cv::Size(width, height), true))
                break;
        }
        cv::utils::logging::setLogLevel(prev);
        if (!writer_.isOpened())
            throw std::runtime_error(path + ": cannot create the video (no OpenCV videoio encoder for it, or the "
                                     "folder is not writable)");
    }

    ~OpenCvVideoWriter() override {
        try {
            close();
        } catch (...) {
        }
    }

    void write(const Image& frame) override {
        if (frame.width != width_ || frame.height != height_)
            throw std::invalid_argument(path_ + ": frame size " + std::to_string(frame.width) + "x" +
                                        std::to_string(frame.height) + " differs from the video's " +
                                        std::to_string(width_) + "x" + std::to_string(height_));
        if (!writer_.isOpened()) throw std::runtime_error(path_ + ": video already closed");
        writer_.write(bgr_mat_from_image(frame));
    }

    void close() override {
        if (writer_.isOpened()) writer_.release();
    }

private:
    std::string path_;
    int width_, height_;
    cv::VideoWriter writer_;
};

}  // namespace

std::unique_ptr<VideoWriter> open_opencv_video_writer(const std::string& path, int width, int height, double fps) {
    return std::make_unique<OpenCvVideoWriter>(path, width, height, fps);
}

}  // namespace exot
