// Where frames come from: a folder of images, a video file, or a camera, behind one
// interface so the tracking loop does not care which. Every source delivers RGB Images
// (OpenCV's BGR and grayscale are converted on the way in).
//
// Which sources exist depends on the build: the dynamic build reads video files and cameras
// through OpenCV videoio; the static build (EXOT_STATIC) cannot link videoio from Debian's
// packages, so it reads cameras directly through V4L2 and has no video-file input.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "tracker/core/image.h"

namespace exot {

class FrameSource {
public:
    virtual ~FrameSource() = default;

    // Reads the next frame into `out` and, when `name` is non-null, a label for it (the file
    // name for a folder, "clip.mp4#12" for a video, "camera 0#12" for a camera). Returns
    // false at the end of the sequence. A frame that cannot be read throws
    // std::runtime_error naming it, so a run never silently skips frames.
    virtual bool next(Image& out, std::string* name) = 0;

    // One line for the terminal: kind, path or device, frame count or size when known.
    virtual std::string describe() const = 0;

    // The folder holding the frames (for init.txt and groundtruth.txt beside them); "" for
    // videos and cameras.
    virtual std::string folder() const { return ""; }

    // A camera never ends by itself.
    virtual bool live() const { return false; }

    // Frames per second when the source knows it (videos, cameras); 0 otherwise.
    virtual double fps() const { return 0; }
};

// A folder's PNG/JPEG frames in name order (list_frames). Throws std::runtime_error for a
// missing folder or one without frames.
std::unique_ptr<FrameSource> open_folder_source(const std::string& dir);

// A video file through OpenCV videoio. Throws std::runtime_error when the file is missing,
// no backend can open it, or it holds no frame; in the static build always throws
// "video files need the dynamic build (OpenCV videoio)".
std::unique_ptr<FrameSource> open_video_source(const std::string& path);

// Camera /dev/video<index>: OpenCV videoio in the dynamic build, V4L2 in the static build.
// Asks for width x height (the driver may choose the nearest size it supports). Throws
// std::runtime_error when the camera cannot be opened.
std::unique_ptr<FrameSource> open_camera_source(int index, int width = 640, int height = 480);

// The V4L2 reader itself (both builds, Linux): MJPEG when the camera offers it, else YUYV.
std::unique_ptr<FrameSource> open_v4l2_camera(int index, int width = 640, int height = 480);

// camera >= 0: that camera (frames_or_video must then be empty); otherwise a directory is a
// folder source and a file a video. Throws std::invalid_argument when neither or both are
// given, std::runtime_error when the source cannot be opened.
std::unique_ptr<FrameSource> make_frame_source(const std::string& frames_or_video, int camera);

// True when this build reads video files (OpenCV videoio linked in).
bool video_files_supported();

// Packed YUYV (YUY2) 4:2:2 to RGB with the BT.601 limited-range matrix, as cameras deliver
// it and as OpenCV's COLOR_YUV2RGB_YUYV converts it. `stride` is the bytes per source row;
// `width` must be even.
void yuyv_to_rgb(const uint8_t* yuyv, int width, int height, size_t stride, uint8_t* rgb);

// UVC cameras commonly send MJPEG frames without Huffman tables (the standard ones of JPEG
// Annex K.3 are implied). Returns the frame with those tables inserted before the first SOS
// marker when it has no DHT segment, otherwise an unchanged copy.
std::vector<uint8_t> jpeg_with_default_huffman(const uint8_t* data, size_t size);

}  // namespace exot
