// Writing annotated frames as a video file (`exot track --visualize OUT.mp4`): OpenCV videoio
// in the dynamic build; the static build has no video encoder and says so.
#pragma once

#include <memory>
#include <string>

#include "tracker/core/image.h"

namespace exot {

class VideoWriter {
public:
    virtual ~VideoWriter() = default;
    // Frames must all have the size the writer was opened with (std::invalid_argument otherwise).
    virtual void write(const Image& frame) = 0;
    // Finishes the file; also done by the destructor. Throws std::runtime_error on failure.
    virtual void close() = 0;
};

// True for names ending in .mp4 or .avi (any case): the outputs open_video_writer makes.
bool is_video_file_name(const std::string& path);

// True when this build can encode video (OpenCV videoio linked in).
bool video_output_supported();

// .mp4: MPEG-4 part 2 ('mp4v'), .avi: Motion JPEG. Throws std::runtime_error when the file
// cannot be created, and in the static build always ("... need the dynamic build (OpenCV videoio)").
std::unique_ptr<VideoWriter> open_video_writer(const std::string& path, int width, int height, double fps);

}  // namespace exot
