#include "tracker/eval/sequence_runner.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "tracker/io/image_codec.h"

namespace exot {

SequenceRun run_sequence(TrackingLoop& tracker, const Sequence& seq, const std::function<void(size_t)>& on_frame) {
    SequenceRun r;
    r.init_frame = seq.first_present();
    ResolvedSettings& s = r.fingerprint.settings;  // the weights' fingerprint is the caller's to add
    s.epsilon = tracker.epsilon();
    s.exit_window = tracker.exit_decision().window();
    s.exit_threshold = tracker.exit_decision().threshold();
    s.exit_hold = tracker.exit_hold();
    s.odin = tracker.odin();
    r.fingerprint.recorded = true;
    const float nan = NAN;
    try {
        for (size_t i = 0; i < seq.size(); ++i) {
            if (i < r.init_frame) {
                r.add(Box{-1, -1, -1, -1}, nan, nan, nan, nan, -1, 0);
            } else if (i == r.init_frame) {
                const FrameResult f = tracker.initialize(load_image(seq.frames[i]), seq.ground_truth[i]);
                r.add(f.box, f.conf, nan, nan, nan, 0, f.ms / 1000.0);
            } else {
                const FrameResult f = tracker.track(load_image(seq.frames[i]));
                r.add(f.box, f.conf, f.score, f.score_perturbed, f.score_avg, f.exit ? 1 : 0, f.ms / 1000.0);
            }
            if (on_frame) on_frame(i);
        }
    } catch (const std::exception& e) {
        throw std::runtime_error("sequence " + seq.name + ": " + e.what());
    }
    return r;
}

}  // namespace exot
