#include "tracker/io/source_tracking.h"

#include <chrono>
#include <stdexcept>

#include "tracker/core/clock.h"
#include "tracker/io/tensor_dump.h"

namespace exot {

SourceRunSummary track_source(TrackingLoop& tracker, FrameSource& source, const Box& init,
                              const SourceTrackingOptions& o, const SourceTrackingCallbacks& cb) {
    auto stopped = [&] { return o.stop && *o.stop; };
    SourceRunSummary run;
    Image img;
    std::string name;
    FrameRecordContext ctx;
    // Reads the next frame into img/name/ctx: 1 read, 0 end of source, -1 skipped (reported).
    auto read = [&]() -> int {
        ctx = FrameRecordContext{};
        const double t0 = monotonic_seconds();
        name.clear();
        try {
            if (!source.next(img, &name)) return 0;
        } catch (const FrameReadError& e) {
            if (!o.skip_bad_frames) throw;
            ++run.frame_errors;
            if (cb.on_error) cb.on_error(name, e.what());
            return -1;
        }
        const double t1 = monotonic_seconds();
        const double captured = source.capture_time();
        ctx.t_capture = std::isfinite(captured) ? captured : t0;
        ctx.ms_read = (t1 - t0) * 1e3;
        return 1;
    };
    auto finish = [&](const FrameResult& r) {
        ctx.t_done = monotonic_seconds();
        ctx.t_done_wall = wall_seconds();
        ctx.ms_total = ctx.ms_read + r.ms;
        run.dropped = source.dropped();
        cb.on_frame(r, img, name, ctx);
        ++run.frames;
    };

    Box last_init = init;
    for (;;) {  // the first readable frame initialises
        const int got = read();
        if (got == 0) throw std::runtime_error(source.describe() + ": no frames" + (run.frame_errors ? " that can be read" : ""));
        if (got > 0) break;
        if (stopped()) {
            run.end = "signal";
            return run;
        }
    }
    finish(tracker.initialize(img, init));
    long count = 1;
    run.end = "end of source";
    while (true) {
        if (stopped()) {
            run.end = "signal";
            break;
        }
        if (o.max_frames >= 0 && count >= o.max_frames) {
            run.end = "max-frames";
            break;
        }
        if (o.replay && !o.replay->has_frame(static_cast<size_t>(count))) {
            run.end = "end of replay";
            break;
        }
        int got = 0;
        try {
            got = read();
        } catch (const std::exception&) {
            if (stopped()) {  // the signal interrupted the camera's wait for a frame
                run.end = "signal";
                break;
            }
            throw;
        }
        if (got == 0) break;
        ++count;  // a skipped frame counts against --max-frames too: it was a frame of the source
        if (got < 0) continue;

        bool quit = false, reinit = false;
        Box reinit_box;
        if (o.control)
            for (const ControlCommand& c : o.control->take()) {
                if (c.kind == ControlCommand::Quit) {
                    quit = true;
                    if (cb.on_control) cb.on_control(c, "");
                } else if (c.kind == ControlCommand::Init || c.kind == ControlCommand::Reset) {
                    reinit = true;
                    reinit_box = c.kind == ControlCommand::Init ? c.box : last_init;
                    if (cb.on_control) cb.on_control(c, "");
                } else if (cb.on_control) {
                    cb.on_control(c, c.error);
                }
            }
        if (quit) {
            run.end = "quit";
            break;
        }
        if (reinit) {
            try {
                finish(tracker.initialize(img, reinit_box));
                last_init = reinit_box;
                continue;
            } catch (const std::invalid_argument& e) {
                ControlCommand c;
                c.kind = ControlCommand::Init;
                c.box = reinit_box;
                if (cb.on_control) cb.on_control(c, std::string("cannot initialise there: ") + e.what());
            }
        }
        FrameResult r;
        try {
            r = o.replay ? o.replay->track(tracker, img, static_cast<size_t>(count - 1)) : tracker.track(img);
        } catch (const std::invalid_argument& e) {
            // A frame of another size than the initialisation frame (the tracker is unchanged).
            const std::string message = name + ": " + e.what();
            if (!o.skip_bad_frames) throw std::runtime_error(message);
            ++run.frame_errors;
            if (cb.on_error) cb.on_error(name, message);
            continue;
        }
        finish(r);
        run.ms.add(r.ms);
        if (!o.dump_dir.empty() && r.frame == 1) {
            const OdinStepView odin = tracker.odin_step();
            write_dump(o.dump_dir, collect_dump(tracker.network(), &odin));
        }
    }
    run.dropped = source.dropped();
    return run;
}

}  // namespace exot
