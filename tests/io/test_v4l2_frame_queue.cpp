// The V4L2 reader's buffer choice (latest-frame mode) over a fake driver queue: the real one needs
// a camera, which the test machines do not have. The fake keeps the driver's semantics that the
// choice relies on: filled buffers come out of DQBUF oldest first, EAGAIN when none is filled,
// and a queued buffer is refilled later.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cerrno>
#include <cmath>
#include <deque>
#include <set>
#include <stdexcept>

#include "tests/support/test_support.h"
#include "tracker/io/v4l2_frame_queue.h"

using namespace exot;

namespace {

class FakeQueue : public V4l2Device {
public:
    explicit FakeQueue(unsigned buffers) {
        for (unsigned i = 0; i < buffers; ++i) empty.insert(i);
    }
    // The camera fills `n` buffers (oldest empty ones first), with increasing sequence numbers.
    void capture(int n) {
        for (int k = 0; k < n && !empty.empty(); ++k) {
            const unsigned i = *empty.begin();
            empty.erase(empty.begin());
            v4l2_buffer b{};
            b.index = i;
            b.sequence = next_seq++;
            b.flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
            b.timestamp.tv_sec = 100 + b.sequence;
            b.timestamp.tv_usec = 250000;
            filled.push_back(b);
        }
    }
    int wait(int) override {
        if (wait_error) {
            errno = EIO;
            return -1;
        }
        return filled.empty() ? 0 : 1;
    }
    int dequeue(v4l2_buffer& b) override {
        if (filled.empty()) {
            errno = EAGAIN;
            return -1;
        }
        b = filled.front();
        filled.pop_front();
        out.insert(b.index);
        return 0;
    }
    int queue(v4l2_buffer& b) override {
        if (!out.count(b.index)) {
            errno = EINVAL;
            return -1;
        }
        out.erase(b.index);
        empty.insert(b.index);
        ++requeued;
        return 0;
    }
    std::deque<v4l2_buffer> filled;
    std::set<unsigned> empty, out;
    unsigned next_seq = 0;
    int requeued = 0;
    bool wait_error = false;
};

}  // namespace

TEST_CASE("latest-frame mode hands on the newest filled buffer and gives the stale ones back") {
    FakeQueue q(4);
    q.capture(3);  // the tracker fell behind: three frames wait
    DequeuedBuffer d = dequeue_frame(q, true, 1000, "camera 0#0");
    CHECK(d.buf.sequence == 2);  // the newest
    CHECK(d.dropped == 2);
    CHECK(q.requeued == 2);     // the two stale buffers went straight back to the driver
    CHECK(q.out.size() == 1);  // only the one handed on is out
    CHECK(buffer_capture_time(d.buf) == doctest::Approx(102.25));
    q.queue(d.buf);
    q.capture(1);
    d = dequeue_frame(q, true, 1000, "camera 0#1");
    CHECK(d.buf.sequence == 3);
    CHECK(d.dropped == 0);  // nothing was waiting: nothing dropped
}

TEST_CASE("every-frame mode hands on the oldest and drops nothing") {
    FakeQueue q(4);
    q.capture(3);
    for (unsigned want = 0; want < 3; ++want) {
        DequeuedBuffer d = dequeue_frame(q, false, 1000, "camera 0");
        CHECK(d.buf.sequence == want);
        CHECK(d.dropped == 0);
        q.queue(d.buf);
    }
}

TEST_CASE("no frame in time and a failed wait are errors naming the camera") {
    FakeQueue q(2);
    CHECK(exot_test::contains(exot_test::error_of([&] { dequeue_frame(q, true, 500, "camera 3#7"); }),
                              "camera 3#7: the camera delivered no frame within 0.5 s"));
    q.capture(1);
    q.wait_error = true;
    CHECK(exot_test::contains(exot_test::error_of([&] { dequeue_frame(q, true, 500, "camera 3#8"); }),
                              "camera 3#8: waiting for a frame failed"));
}

TEST_CASE("capture time: only monotonic driver timestamps count") {
    v4l2_buffer b{};
    b.timestamp.tv_sec = 5;
    b.timestamp.tv_usec = 500000;
    b.flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
    CHECK(buffer_capture_time(b) == 5.5);
    b.flags = V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN;
    CHECK(std::isnan(buffer_capture_time(b)));
}
