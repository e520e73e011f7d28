// Where frames come from: a folder of images, a video file, or a camera, behind one
// interface so the tracking loop does not care which. Every source delivers RGB Images
// (OpenCV's BGR and grayscale are converted on the way in).
//
// Which sources exist depends on the build: the dynamic build reads video files and cameras
// through OpenCV videoio; the static build (EXOT_STATIC) cannot link videoio from Debian's
// packages, so it reads cameras directly through V4L2 and has no video-file input.
#pragma once

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "tracker/core/image.h"

namespace exot {

// One frame could not be read (a corrupt file, a frame the decoder refuses, a buffer the camera
// driver marked bad) but the source can go on with the next one. Any other exception from
// next() means the source itself failed.
class FrameReadError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class FrameSource {
public:
    virtual ~FrameSource() = default;

    // Reads the next frame into `out` and, when `name` is non-null, a label for it (the file
    // name for a folder, "clip.mp4#12" for a video, "camera 0#12" for a camera). Returns
    // false at the end of the sequence. A frame that cannot be read throws FrameReadError
    // naming it (the caller decides whether to skip it: never silently); a failed source throws
    // std::runtime_error.
    virtual bool next(Image& out, std::string* name) = 0;

    // When the last frame next() returned was captured, in monotonic seconds (CLOCK_MONOTONIC),
    // if the source knows (a V4L2 camera's driver timestamp); NaN otherwise.
    virtual double capture_time() const { return NAN; }

    // Frames the source dropped so far to deliver the newest one (a camera's latest-frame mode).
    virtual long dropped() const { return 0; }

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

struct CameraOptions {
    std::string device;             // "/dev/video0", "/dev/v4l/by-id/...", or a number N = /dev/videoN
    int width = 640, height = 480;  // asked for; the driver may choose the nearest size it supports
    double fps = 0;                 // > 0: asked for (the driver may round it)
    // Deliver the newest frame the camera has, dropping the older queued ones (counted by
    // dropped()): a tracker slower than the camera then works on fresh frames. false: every
    // frame in capture order (they age while the tracker falls behind).
    bool latest = true;
};

// "N" -> "/dev/videoN"; a path stays as given. Throws std::invalid_argument for "" or a negative N.
std::string camera_device_path(const std::string& device_or_index);

// The camera: the V4L2 reader (MJPEG or YUYV); in the dynamic build OpenCV videoio for a camera
// offering neither. Throws std::runtime_error when the camera cannot be opened.
std::unique_ptr<FrameSource> open_camera_source(const CameraOptions& options);

// The V4L2 reader itself (both builds, Linux): MJPEG when the camera offers it, else YUYV.
std::unique_ptr<FrameSource> open_v4l2_camera(const CameraOptions& options);

// /dev/video<index> with the other options at their defaults (index < 0: std::invalid_argument).
std::unique_ptr<FrameSource> open_camera_source(int index, int width = 640, int height = 480);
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
