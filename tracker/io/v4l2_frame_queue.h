// How the V4L2 reader picks the buffer to hand on, over the three driver calls it needs (wait,
// dequeue, queue), so the choice can be checked without a camera. In latest-frame mode every
// buffer the driver has already filled is dequeued, the newest kept and the others given back
// at once (counted as dropped): a tracker slower than the camera then works on the frame just
// captured instead of one that waited in the queue.
#pragma once

#include <linux/videodev2.h>

#include <string>

namespace exot {

class V4l2Device {
public:
    virtual ~V4l2Device() = default;
    // Waits up to timeout_ms for a filled buffer: > 0 ready, 0 timed out, < 0 failed (errno set;
    // EINTR is retried by the caller).
    virtual int wait(int timeout_ms) = 0;
    // VIDIOC_DQBUF: 0 on success, -1 with errno (EAGAIN: nothing filled yet).
    virtual int dequeue(v4l2_buffer& buf) = 0;
    // VIDIOC_QBUF: 0 on success, -1 with errno.
    virtual int queue(v4l2_buffer& buf) = 0;
};

struct DequeuedBuffer {
    v4l2_buffer buf{};
    long dropped = 0;  // older filled buffers given back unused for this one
};

// Waits for a filled buffer and dequeues it; with `latest`, then also every further buffer
// already filled, keeping the newest (by the driver's order) and queueing the others again.
// The caller queues the returned buffer back when done. Throws std::runtime_error (prefixed
// with `label`) on a failed wait or dequeue, or when nothing arrives within timeout_ms.
DequeuedBuffer dequeue_frame(V4l2Device& dev, bool latest, int timeout_ms, const std::string& label);

// The buffer's driver timestamp in CLOCK_MONOTONIC seconds, or NaN when the driver does not
// stamp buffers with that clock.
double buffer_capture_time(const v4l2_buffer& buf);

}  // namespace exot
