#pragma once
// Latest-frame mode for a live source: a reader thread pulls frames as fast as the device gives
// them and keeps only the newest, so a tracker slower than the camera always gets the frame
// captured last, never one that waited in a queue. A frame replaced before it was taken counts
// as dropped. Header-only and independent of the device: the OpenCV camera plugs its read call
// in (frame_source_opencv.cpp), the tests plug in a scripted one.
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>

namespace exot {

template <class Frame>
class LatestFrameSlot {
public:
    // read(frame) fills one frame and says whether it is good; it may block (the device's pace).
    using ReadFn = std::function<bool(Frame&)>;

    enum class Take {
        Good,        // a good frame
        BadFrame,    // the device delivered a frame that cannot be used (skippable)
        Timeout,     // nothing new within the wait
        DeviceGone,  // more than max_failures reads failed in a row: the reader has stopped
    };

    LatestFrameSlot(ReadFn read, int max_failures) : read_(std::move(read)), max_failures_(max_failures) {
        thread_ = std::thread([this] { loop(); });
    }
    LatestFrameSlot(const LatestFrameSlot&) = delete;
    LatestFrameSlot& operator=(const LatestFrameSlot&) = delete;

    // Stops after the read in progress returns (a blocked device read is not interrupted).
    ~LatestFrameSlot() {
        {
            std::lock_guard<std::mutex> lock(mu_);
            stop_ = true;
        }
        if (thread_.joinable()) thread_.join();
    }

    // Waits up to `wait` for a frame newer than the last one taken. capture_time: steady-clock
    // seconds when the read returned (the closest to the exposure this side of the driver).
    Take take(Frame& out, double& capture_time, std::chrono::milliseconds wait) {
        std::unique_lock<std::mutex> lock(mu_);
        if (!ready_.wait_for(lock, wait, [&] { return fresh_ || gone_; })) return Take::Timeout;
        if (!fresh_) return Take::DeviceGone;
        fresh_ = false;
        capture_time = newest_time_;
        if (newest_bad_) return Take::BadFrame;
        out = std::move(newest_);
        return Take::Good;
    }

    long dropped() const {
        std::lock_guard<std::mutex> lock(mu_);
        return dropped_;
    }

private:
    void loop() {
        int failures = 0;
        for (;;) {
            Frame f{};
            const bool ok = read_(f);
            const double t = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
            std::lock_guard<std::mutex> lock(mu_);
            if (stop_) return;
            failures = ok ? 0 : failures + 1;
            if (failures > max_failures_) {  // the device is gone, not one bad frame
                gone_ = true;
                ready_.notify_all();
                return;
            }
            if (fresh_) ++dropped_;
            newest_ = std::move(f);
            newest_bad_ = !ok;
            newest_time_ = t;
            fresh_ = true;
            ready_.notify_all();
        }
    }

    ReadFn read_;
    const int max_failures_;
    mutable std::mutex mu_;
    std::condition_variable ready_;
    Frame newest_{};
    double newest_time_ = 0;
    bool fresh_ = false, newest_bad_ = false, gone_ = false, stop_ = false;
    long dropped_ = 0;
    std::thread thread_;  // last: started once every member above exists
};

}  // namespace exot
