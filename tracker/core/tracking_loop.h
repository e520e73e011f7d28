// The EXOT tracking loop: initialise on a frame and box; then per frame crop the search
// region around the previous box, run the network, map the box back into the image, score
// the target's presence, and every `update_interval` frames refresh the dynamic template
// when the confidence is high enough. Crop, rounding and box rules follow upstream exactly.
#pragma once

#include <cmath>
#include <functional>
#include <memory>

#include "tracker/core/box.h"
#include "tracker/core/crop.h"
#include "tracker/core/exit_decision.h"
#include "tracker/model/exot_network.h"
#include "tracker/core/image.h"
#include "tracker/model/ood_gradient.h"

namespace exot {

struct TrackerOptions {
    double epsilon = -1;        // ODIN step; < 0: the weights file's default
    int exit_window = -1;       // moving-average frames; < 1: the file's default
    double exit_threshold = NAN;  // NaN: the file's default
    int exit_hold = -1;         // hold the search state on low-score frames: 0 off, 1 on, < 0 the file's default
    double hold_threshold = NAN;  // the hold's threshold on the frame's score; NaN: the exit threshold in effect
    bool odin = true;           // run the perturbation (otherwise score_perturbed = score)
    // Hysteresis of the exit flag (ExitDecision): consecutive frames below / above the
    // threshold before it goes up / down; < 1: 1 (frame by frame, as upstream).
    int exit_frames_on = 1, exit_frames_off = 1;
    bool keep_intermediates = false;
    // The GEMM-based kernels of every graph (null: ours); the benchmark's baseline passes its own.
    const GemmKernelSet* gemm_kernels = nullptr;
};

// What a frame's box is, for a program acting on it:
//   Tracking: the box is this frame's measurement of the target;
//   Held:     the frame scored below the exit threshold (or its box collapsed, or the network gave
//             NaN/Inf) while the exit flag is still down: the box is where the target was last
//             seen, not a measurement;
//   Exited:   the exit flag is up: the target has left the view; the box is the last-seen place.
enum class TrackState { Tracking, Held, Exited };
const char* track_state_name(TrackState s);  // "tracking", "held", "exited"

// The settings a TrackingLoop runs with: each option, or the weights file's default where it
// is unset. What `exot eval` records beside its results.
struct ResolvedSettings {
    double epsilon = 0;
    int exit_window = 0;
    double exit_threshold = 0;
    bool exit_hold = false;
    bool odin = true;
    int exit_frames_on = 1, exit_frames_off = 1;
    double hold_threshold = NAN;  // NaN: the hold compares with the exit threshold (the options set none)
};
ResolvedSettings resolve_settings(const ExotConfig& config, const TrackerOptions& opt);

struct FrameResult {
    int frame = 0;            // 0 = the initialisation frame
    Box box;                  // output box in image pixels (after clip_box)
    Box crop_state;           // the box the search crop was taken around
    double resize_factor = 0;
    float pred[4] = {0, 0, 0, 0};   // raw normalised (cx, cy, w, h) in the crop
    float conf_logit = 0;
    float conf = 0;           // sigmoid(conf_logit): the template-update score
    float score = 0;          // S(x) on the unperturbed feature (max f for version ori)
    float score_perturbed = 0;  // S(x_hat) after the ODIN step
    float score_avg = 0;      // moving average of score_perturbed
    bool exit = false;        // the tracker says the target is absent
    int f_argmax = -1, f_pert_argmax = -1;
    float f_max = 0, h_max = 0, g = 0;
    bool template_updated = false;
    // exit_hold: the frame's perturbed score was below the exit threshold (or its box had
    // collapsed below 1/16 of the initial area), so `box` is the held
    // search state (centred where the crop was, of the initial box's size; the prediction is in
    // `pred`) and no template update ran.
    bool held = false;
    // The network produced a NaN or Inf (box, confidence, or an OOD output h, g, f before or
    // after the ODIN step). The frame then carries no measurement: `box` is the box the crop
    // was taken around (the previous state), the template is not updated, the exit decision
    // is not fed (score_avg and exit repeat the previous frame's), and the raw fields (pred,
    // conf, scores) are left as computed, for diagnosis.
    bool non_finite = false;
    TrackState state = TrackState::Tracking;
    int frames_since_measured = 0;  // 0 on a Tracking frame (and the initialisation frame), else +1 per frame
    bool exit_event = false;    // the exit flag went up on this frame
    bool return_event = false;  // the exit flag went down on this frame (the target is back)
    int width = 0, height = 0;  // the frame's size
    bool measured() const { return state == TrackState::Tracking; }
    double ms = 0;            // wall time of the frame
    double ood_ms = 0;        // of which: the OOD head's forward on the search feature
    double odin_ms = 0;       //           the ODIN step (gradient, perturbation, head re-run)
    double template_ms = 0;   //           the template update (0 when none)
};

class TrackingLoop {
public:
    TrackingLoop(std::shared_ptr<const ExotWeights> weights, const TrackerOptions& opt = {});

    // Throws std::invalid_argument for an empty frame or an unusable box (the state is then unchanged).
    FrameResult initialize(const Image& frame, const Box& box);
    // track() and track_from() throw std::invalid_argument (state unchanged) for a frame whose size
    // differs from the initialisation frame's: the boxes would be in another image's pixels.
    FrameResult track(const Image& frame);
    // Replay: crop around `state` instead of the tracker's own previous box, and replace the
    // dynamic template only when `update_template` says so (the reference's decision).
    FrameResult track_from(const Image& frame, const Box& state, bool update_template);

    bool initialized() const { return initialized_; }
    int frame_id() const { return frame_id_; }
    const Box& state() const { return state_; }
    bool exit_aware() const { return net_.ood_head() != nullptr; }
    double epsilon() const { return epsilon_; }
    bool exit_hold() const { return exit_hold_; }
    bool odin() const { return opt_.odin; }
    ExotNetwork& network() { return net_; }
    const ExitDecision& exit_decision() const { return exit_; }
    // The ODIN step of the last tracked frame (gradient, sign tensor, x_hat and the head run on
    // x_hat), for the dumps; all null when no step ran. The network's own OOD head keeps the
    // unperturbed activations.
    OdinStepView odin_step() const;
    // Test hooks, to inject NaN or Inf; empty by default. `pre_search` runs when a frame's
    // network inputs are ready (network().search_input(), sequence_pos(), sequence_mask()),
    // `post_search` on the frame's raw box and confidence logit before the tracker reads them.
    struct TestHooks {
        std::function<void(ExotNetwork&)> pre_search;
        std::function<void(float* pred_cxcywh, float* conf_logit)> post_search;
    };
    void set_test_hooks(TestHooks hooks) { hooks_ = std::move(hooks); }

private:
    FrameResult step(const Image& frame, const Box& state, int update_rule);
    void set_template(const Image& frame, const Box& box, int slot);
    // grad = d(-S)/dx of the network's head, x_hat = x - eps * sign, S(x_hat) on perturbed_head_.
    void run_odin_step(OodHead& head);

    ExotNetwork net_;
    TrackerOptions opt_;
    double epsilon_ = 0;
    bool exit_hold_ = false;
    double hold_threshold_ = 0;
    ExitDecision exit_;
    Crop crop_;
    std::vector<uint8_t> feat_mask_;
    std::vector<float> pos_;
    std::unique_ptr<OodGradient> odin_grad_;
    std::unique_ptr<OodHead> perturbed_head_;           // the OOD head re-run on x_hat
    std::vector<float> odin_gradient_, odin_sign_, odin_x_hat_;
    bool odin_ran_ = false;
    TestHooks hooks_;
    Box state_;
    Box init_box_;  // the initial box: the target's size while exit_hold holds the search state
    int init_width_ = 0, init_height_ = 0;  // every tracked frame must have the initial frame's size
    int frames_since_measured_ = 0;
    bool exit_flag_ = false;  // the previous frame's exit flag, for the edges
    int frame_id_ = 0;
    bool initialized_ = false;
};

}  // namespace exot
