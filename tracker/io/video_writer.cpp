#include "tracker/io/video_writer.h"

#include <cctype>
#include <stdexcept>

namespace exot {

#if EXOT_HAVE_VIDEOIO
// tracker/io/video_writer_opencv.cpp, compiled only when OpenCV videoio is linked in.
std::unique_ptr<VideoWriter> open_opencv_video_writer(const std::string& path, int width, int height, double fps);
#endif

bool is_video_file_name(const std::string& path) {
    if (path.size() < 4) return false;
    std::string ext = path.substr(path.size() - 4);
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".mp4" || ext == ".avi";
}

bool video_output_supported() {
#if EXOT_HAVE_VIDEOIO
    return true;
#else
    return false;
#endif
}

std::unique_ptr<VideoWriter> open_video_writer(const std::string& path, int width, int height, double fps) {
    if (!is_video_file_name(path)) throw std::invalid_argument(path + ": a video output must end in .mp4 or .avi");
    if (width <= 0 || height <= 0) throw std::invalid_argument(path + ": video frames need a positive size");
#if EXOT_HAVE_VIDEOIO
    return open_opencv_video_writer(path, width, height, fps > 0 ? fps : 30.0);
#else
    throw std::runtime_error(path + ": video output needs the dynamic build (OpenCV videoio); "
                             "give a folder to write PNG frames instead");
#endif
}

}  // namespace exot
