#include "tracker/io/v4l2_frame_queue.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace exot {

DequeuedBuffer dequeue_frame(V4l2Device& dev, bool latest, int timeout_ms, const std::string& label) {
    auto fail = [&](const char* what) {
        throw std::runtime_error(label + ": " + what + " (" + std::strerror(errno) + ")");
    };
    DequeuedBuffer got;
    got.buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    got.buf.memory = V4L2_MEMORY_MMAP;
    for (;;) {
        const int r = dev.wait(timeout_ms);
        if (r < 0 && errno == EINTR) continue;
        if (r < 0) fail("waiting for a frame failed");
        if (r == 0) {
            char s[32];
            std::snprintf(s, sizeof s, "%g", timeout_ms / 1000.0);
            throw std::runtime_error(label + ": the camera delivered no frame within " + s + " s");
        }
        if (dev.dequeue(got.buf) == 0) break;
        if (errno != EAGAIN) fail("cannot dequeue a frame");
    }
    if (!latest) return got;
    for (;;) {
        v4l2_buffer newer{};
        newer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        newer.memory = V4L2_MEMORY_MMAP;
        if (dev.dequeue(newer) != 0) {
            if (errno == EAGAIN) return got;  // nothing newer is filled: `got` is the newest
            const int e = errno;
            dev.queue(got.buf);
            errno = e;
            fail("cannot dequeue a frame");
        }
        if (dev.queue(got.buf) != 0) fail("cannot give a stale buffer back to the driver");
        got.buf = newer;
        ++got.dropped;
    }
}

double buffer_capture_time(const v4l2_buffer& buf) {
    if ((buf.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) return NAN;
    if (buf.timestamp.tv_sec == 0 && buf.timestamp.tv_usec == 0) return NAN;
    return static_cast<double>(buf.timestamp.tv_sec) + 1e-6 * static_cast<double>(buf.timestamp.tv_usec);
}

}  // namespace exot
