#include "tracker/io/source_tracking.h"

#include <stdexcept>

#include "tracker/io/tensor_dump.h"

namespace exot {

FrameTimeMedian track_source(TrackingLoop& tracker, FrameSource& source, const Box& init,
                                 const SourceTrackingOptions& o, const TrackedFrameCallback& on_frame) {
    auto stopped = [&] { return o.stop && *o.stop; };
    Image img;
    std::string name;
    FrameTimeMedian ms;
    if (!source.next(img, &name)) throw std::runtime_error(source.describe() + ": no frames");
    on_frame(tracker.initialize(img, init), img, name);
    size_t count = 1;
    while (!stopped() && (o.max_frames < 0 || count < static_cast<size_t>(o.max_frames))) {
        if (o.replay && !o.replay->has_frame(count)) break;
        bool got = false;
        try {
            got = source.next(img, &name);
        } catch (const std::exception&) {
            if (stopped()) break;  // Ctrl-C interrupted the camera's wait for a frame
            throw;
        }
        if (!got) break;
        const FrameResult r = o.replay ? o.replay->track(tracker, img, count) : tracker.track(img);
        on_frame(r, img, name);
        ++count;
        ms.add(r.ms);
        if (!o.dump_dir.empty() && r.frame == 1) {
            const OdinStepView odin = tracker.odin_step();
            write_dump(o.dump_dir, collect_dump(tracker.network(), &odin));
        }
    }
    return ms;
}

}  // namespace exot
