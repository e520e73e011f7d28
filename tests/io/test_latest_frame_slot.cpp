// The camera's latest-frame mode (tracker/io/latest_frame_slot.h), driven by a scripted device
// instead of a camera: frames carry their sequence number, and the script decides which reads
// fail and how long each read takes. The test machines have no camera; what the camera adds on
// top (cv::VideoCapture::read) is the read call plugged in here.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <set>
#include <thread>

#include "tracker/io/latest_frame_slot.h"

using namespace exot;
using namespace std::chrono_literals;
using Slot = LatestFrameSlot<int>;

namespace {

// A device delivering frames 1, 2, 3, ... one per `period`; reads listed in `bad` fail, and so
// does every read from `dead_from` on. With `gated`, each read also waits for a permit from
// the test, so the test decides exactly when a frame exists (no timing assumptions).
struct ScriptedDevice {
    std::chrono::microseconds period{1000};
    std::set<int> bad;
    int dead_from = 1 << 30;
    bool gated = false;
    std::atomic<int> reads{0}, permits{0};

    bool read(int& frame) {
        if (gated)
            while (permits.load() <= reads.load()) std::this_thread::sleep_for(100us);
        else
            std::this_thread::sleep_for(period);
        frame = ++reads;
        return !bad.count(frame) && frame < dead_from;
    }
};

}  // namespace

TEST_CASE("a slow consumer gets the newest frame and the replaced ones count as dropped") {
    ScriptedDevice dev;
    Slot slot([&](int& f) { return dev.read(f); }, 50);
    int last = 0;
    long taken = 0;
    for (int i = 0; i < 20; ++i) {
        std::this_thread::sleep_for(5ms);  // the tracker is ~5x slower than the camera
        const int read_before = dev.reads.load();
        int f = 0;
        double t = 0;
        REQUIRE(slot.take(f, t, 2s) == Slot::Take::Good);
        CHECK(f > last);  // always newer, never a queued old one
        // The newest: at most the one read still on its way into the slot is newer than it.
        CHECK(f >= read_before - 1);
        CHECK(t > 0);
        last = f;
        ++taken;
    }
    // Every frame read up to the last one taken was either taken or dropped, none handed out twice.
    const long dropped = slot.dropped();
    CHECK(dropped > 0);
    CHECK(taken + dropped >= last - 1);
    CHECK(taken + dropped <= last);
}

TEST_CASE("the same frame is never handed out twice: a consumer that keeps up waits for the next") {
    ScriptedDevice dev;
    dev.gated = true;
    Slot slot([&](int& f) { return dev.read(f); }, 50);
    int f = 0;
    double t = 0;
    CHECK(slot.take(f, t, 20ms) == Slot::Take::Timeout);  // nothing captured yet
    for (int i = 1; i <= 10; ++i) {
        dev.permits = i;  // the camera captures frame i
        REQUIRE(slot.take(f, t, 2s) == Slot::Take::Good);
        CHECK(f == i);
        CHECK(slot.take(f, t, 5ms) == Slot::Take::Timeout);  // frame i is not handed out again
    }
    CHECK(slot.dropped() == 0);
    dev.permits = 1 << 30;  // let the reader run so the destructor's join returns
}

TEST_CASE("a bad frame is reported as such, the next good one follows, and replacing counts as a drop") {
    ScriptedDevice dev;
    dev.gated = true;
    dev.bad = {2, 5};
    Slot slot([&](int& f) { return dev.read(f); }, 50);
    int f = 0;
    double t = 0;
    dev.permits = 1;
    CHECK(slot.take(f, t, 2s) == Slot::Take::Good);
    CHECK(f == 1);
    dev.permits = 2;
    CHECK(slot.take(f, t, 2s) == Slot::Take::BadFrame);
    dev.permits = 3;
    CHECK(slot.take(f, t, 2s) == Slot::Take::Good);
    CHECK(f == 3);
    // Frames 4 (good) and 5 (bad) arrive before the next take: the newest, the bad one, is reported.
    dev.permits = 5;
    for (int waited = 0; slot.dropped() < 1 && waited < 5000; ++waited)  // frame 5 replaces frame 4
        std::this_thread::sleep_for(1ms);
    CHECK(slot.dropped() == 1);
    CHECK(slot.take(f, t, 2s) == Slot::Take::BadFrame);
    dev.permits = 1 << 30;
}

TEST_CASE("a device that stops delivering is reported gone after the failure limit, not before") {
    ScriptedDevice dev;
    dev.period = std::chrono::microseconds(500);
    dev.dead_from = 5;
    Slot slot([&](int& f) { return dev.read(f); }, 10);
    int f = 0;
    double t = 0;
    Slot::Take r = Slot::Take::Good;
    int bad = 0;
    for (int i = 0; i < 100 && r != Slot::Take::DeviceGone; ++i) {
        r = slot.take(f, t, 2s);
        if (r == Slot::Take::BadFrame) ++bad;
    }
    CHECK(r == Slot::Take::DeviceGone);
    // Reads 5..15 fail: the 11th failure in a row ends the reader, and it reads no more.
    std::this_thread::sleep_for(20ms);
    CHECK(dev.reads.load() == 4 + 11);
    CHECK(bad <= 10);
    // Once gone it stays gone, at once.
    CHECK(slot.take(f, t, 2s) == Slot::Take::DeviceGone);
}

TEST_CASE("a device that blocks gives a timeout, and the slot still shuts down") {
    std::atomic<bool> release{false};
    {
        Slot slot(
            [&](int& f) {
                while (!release) std::this_thread::sleep_for(1ms);  // no frame until released
                f = 1;
                return true;
            },
            50);
        int f = 0;
        double t = 0;
        CHECK(slot.take(f, t, 30ms) == Slot::Take::Timeout);
        release = true;
        CHECK(slot.take(f, t, 2s) == Slot::Take::Good);
        CHECK(f == 1);
    }  // the destructor joins the reader after its current read
}
