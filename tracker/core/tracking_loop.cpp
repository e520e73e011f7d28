#include "tracker/core/tracking_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "tracker/model/position_encoding.h"
#include "tracker/core/preprocess.h"

namespace exot {
namespace {

enum UpdateRule { kUpdateByConfidence = 0, kUpdateForced = 1, kUpdateNever = 2 };

Normalization normalization(const ExotConfig& c) {
    Normalization n;
    for (int i = 0; i < 3; ++i) {
        n.mean[i] = c.norm_mean[static_cast<size_t>(i)];
        n.std[i] = c.norm_std[static_cast<size_t>(i)];
    }
    return n;
}

void check_box(const Box& b) {
    if (!std::isfinite(b.x) || !std::isfinite(b.y) || !std::isfinite(b.w) || !std::isfinite(b.h))
        throw std::invalid_argument("box has a non-finite coordinate");
    if (!(b.w > 0) || !(b.h > 0)) throw std::invalid_argument("box has zero or negative size");
}

bool all_finite(const float* v, int n) {
    for (int i = 0; i < n; ++i)
        if (!std::isfinite(v[i])) return false;
    return true;
}

// Every output of the OOD head a score can be taken from (odin_score's max skips NaNs after
// the first element, so the vectors are checked whole).
bool ood_finite(const OodHead& head) {
    const int n = head.weights().classes;
    return (!head.weights().has_g() || std::isfinite(head.g())) && all_finite(head.h(), n) && all_finite(head.f(), n);
}

}  // namespace

const char* track_state_name(TrackState s) {
    switch (s) {
        case TrackState::Tracking: return "tracking";
        case TrackState::Held: return "held";
        case TrackState::Exited: return "exited";
    }
    return "?";
}

ResolvedSettings resolve_settings(const ExotConfig& c, const TrackerOptions& opt) {
    ResolvedSettings r;
    r.epsilon = opt.epsilon >= 0 ? opt.epsilon : c.odin_epsilon;
    r.exit_window = opt.exit_window >= 1 ? opt.exit_window : c.exit_window;
    r.exit_threshold = std::isnan(opt.exit_threshold) ? c.exit_threshold : opt.exit_threshold;
    r.exit_hold = opt.exit_hold >= 0 ? opt.exit_hold == 1 : c.exit_hold;
    r.odin = opt.odin;
    r.exit_frames_on = opt.exit_frames_on;
    r.exit_frames_off = opt.exit_frames_off;
    r.hold_threshold = opt.hold_threshold;
    return r;
}

TrackingLoop::TrackingLoop(std::shared_ptr<const ExotWeights> weights, const TrackerOptions& opt)
    : net_(std::move(weights), opt.keep_intermediates, opt.gemm_kernels ? *opt.gemm_kernels : our_gemm_kernels()),
      opt_(opt) {
    const ResolvedSettings r = resolve_settings(net_.config(), opt);
    epsilon_ = r.epsilon;
    exit_hold_ = r.exit_hold;
    exit_ = ExitDecision(r.exit_window, r.exit_threshold, r.exit_frames_on, r.exit_frames_off);
    hold_threshold_ = std::isnan(r.hold_threshold) ? r.exit_threshold : r.hold_threshold;
    if (const OodHead* ood = net_.ood_head(); ood && opt_.odin) {
        const OodHeadWeights& w = ood->weights();
        odin_grad_ = std::make_unique<OodGradient>(w, net_.gemm_kernels());
        perturbed_head_ = std::make_unique<OodHead>(w, net_.gemm_kernels());
        const size_t n = size_t(w.input_count());
        odin_gradient_.assign(n, 0.f);
        odin_sign_.assign(n, 0.f);
        odin_x_hat_.assign(n, 0.f);
    }
}

void TrackingLoop::run_odin_step(OodHead& head) {
    const ExotConfig& c = net_.config();
    const OodHeadWeights& w = head.weights();
    odin_grad_->input_gradient(head, c.odin_version, odin_gradient_.data());
    // The /std of channels 0..2 applies to dim 1 of the tensor the head receives: feature channels
    // of a token map, elements 0..2 of the hs vector (one "pixel" of in_channels values).
    odin_perturb(head.input(), odin_gradient_.data(), w.input_pixels(), w.in_channels, c.norm_std.data(),
                 static_cast<float>(epsilon_), odin_x_hat_.data(), odin_sign_.data());
    perturbed_head_->forward(odin_x_hat_.data());
    odin_ran_ = true;
}

OdinStepView TrackingLoop::odin_step() const {
    OdinStepView v;
    if (!odin_ran_) return v;
    v.grad = odin_gradient_.data();
    v.sign = odin_sign_.data();
    v.x_hat = odin_x_hat_.data();
    v.perturbed = perturbed_head_.get();
    return v;
}

void TrackingLoop::set_template(const Image& frame, const Box& box, int slot) {
    const ExotConfig& c = net_.config();
    sample_target(frame, box, c.template_factor, c.template_size, crop_);
    normalize_rgb(crop_.rgb.data(), crop_.rgb.size() / 3, normalization(c), net_.template_input());
    const int tf = c.template_feat(), tt = net_.template_tokens();
    feat_mask_ = feature_mask(crop_.mask.data(), c.template_size, c.template_size, tf, tf);
    std::memcpy(net_.sequence_mask() + slot * tt, feat_mask_.data(), size_t(tt));
    sine_position_encoding(feat_mask_.data(), tf, tf, net_.sequence_pos() + size_t(slot) * tt * c.hidden_dim, c.hidden_dim);
    net_.run_template(slot);
}

FrameResult TrackingLoop::initialize(const Image& frame, const Box& box) {
    if (frame.empty()) throw std::invalid_argument("initial frame is empty");
    check_box(box);
    if (box.x >= frame.width || box.y >= frame.height || box.x + box.w <= 0 || box.y + box.h <= 0)
        throw std::invalid_argument("initial box lies outside the " + std::to_string(frame.width) + "x" +
                                    std::to_string(frame.height) + " frame");
    const auto t0 = std::chrono::steady_clock::now();
    set_template(frame, box, 0);
    // Both template slots start as the initial template.
    set_template(frame, box, 1);
    state_ = box;
    init_box_ = box;
    init_width_ = frame.width;
    init_height_ = frame.height;
    frame_id_ = 0;
    frames_since_measured_ = 0;
    exit_flag_ = false;
    exit_.reset();
    initialized_ = true;
    FrameResult r;
    r.width = frame.width;
    r.height = frame.height;
    r.box = box;
    r.crop_state = box;
    r.conf = 1;
    r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

FrameResult TrackingLoop::track(const Image& frame) { return step(frame, state_, kUpdateByConfidence); }

FrameResult TrackingLoop::track_from(const Image& frame, const Box& state, bool update_template) {
    return step(frame, state, update_template ? kUpdateForced : kUpdateNever);
}

FrameResult TrackingLoop::step(const Image& frame, const Box& state, int rule) {
    if (!initialized_) throw std::logic_error("track() before initialize()");
    if (frame.empty()) throw std::invalid_argument("frame is empty");
    if (frame.width != init_width_ || frame.height != init_height_)
        throw std::invalid_argument("frame is " + std::to_string(frame.width) + "x" + std::to_string(frame.height) +
                                    ", the tracker was initialised on a " + std::to_string(init_width_) + "x" +
                                    std::to_string(init_height_) + " frame (initialise again for a new size)");
    check_box(state);
    const auto t0 = std::chrono::steady_clock::now();
    const ExotConfig& c = net_.config();
    sample_target(frame, state, c.search_factor, c.search_size, crop_);
    const int sf = c.search_feat(), tt = net_.template_tokens();
    normalize_rgb(crop_.rgb.data(), crop_.rgb.size() / 3, normalization(c), net_.search_input());
    feat_mask_ = feature_mask(crop_.mask.data(), c.search_size, c.search_size, sf, sf);
    std::memcpy(net_.sequence_mask() + 2 * tt, feat_mask_.data(), size_t(sf) * sf);
    sine_position_encoding(feat_mask_.data(), sf, sf, net_.sequence_pos() + size_t(2 * tt) * c.hidden_dim, c.hidden_dim);
    if (hooks_.pre_search) hooks_.pre_search(net_);
    net_.run_search();

    FrameResult r;
    r.frame = ++frame_id_;
    r.crop_state = state;
    r.resize_factor = crop_.resize_factor;
    std::copy(net_.pred_box(), net_.pred_box() + 4, r.pred);
    r.conf_logit = net_.conf_logit();
    if (hooks_.post_search) hooks_.post_search(r.pred, &r.conf_logit);
    r.conf = 1.0f / (1.0f + std::exp(-r.conf_logit));
    // A non-finite output must not reach the box: clip_box would turn NaN into a plausible
    // box at the frame's corner. Such a frame is flagged and keeps the previous state.
    r.non_finite = !all_finite(r.pred, 4) || !std::isfinite(r.conf_logit);
    const Box mapped = map_box_back(r.pred, state, crop_.resize_factor, c.search_size);
    r.box = r.non_finite ? state : clip_box(mapped, frame.height, frame.width, 10.0);
    odin_ran_ = false;
    if (OodHead* ood = net_.ood_head()) {
        r.f_max = odin_score(*ood, OdinVersion::Ori, &r.f_argmax);
        r.h_max = odin_score(*ood, OdinVersion::H, nullptr);
        r.g = ood->weights().has_g() ? ood->g() : NAN;   // the cls head has no g
        r.score = odin_score(*ood, c.odin_version, nullptr);
        r.score_perturbed = r.score;
        r.f_pert_argmax = r.f_argmax;
        const bool ood_ok = ood_finite(*ood);
        if (odin_grad_ && ood_ok) {
            const auto t1 = std::chrono::steady_clock::now();
            run_odin_step(*ood);
            r.odin_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
            r.score_perturbed = odin_score(*perturbed_head_, c.odin_version, nullptr);
            odin_score(*perturbed_head_, OdinVersion::Ori, &r.f_pert_argmax);
        }
        if (!ood_ok || (odin_ran_ && !ood_finite(*perturbed_head_))) r.non_finite = true;
        if (r.non_finite) {
            r.box = state;
            r.score_avg = static_cast<float>(exit_.average());
        } else {
            r.score_avg = static_cast<float>(exit_.add(r.score_perturbed));
        }
        r.exit = exit_.exit();
        // A box shrunk below 1/16 of the initial area is a sliver of a target leaving the view
        // (zoom changes alone stay far above that), not a position to re-centre on.
        const bool collapsed = r.box.w * r.box.h < init_box_.w * init_box_.h / 16.0;
        if (exit_hold_ && !r.non_finite && (r.score_perturbed < hold_threshold_ || collapsed)) {
            // Where the target was last seen, at its initial size: while it leaves the view its
            // visible part (and the predicted box, and with it the search region) shrinks to a
            // few pixels, from which a returning target could not be found again.
            r.held = true;
            const double cx = state.x + 0.5 * state.w, cy = state.y + 0.5 * state.h;
            const Box held{cx - 0.5 * init_box_.w, cy - 0.5 * init_box_.h, init_box_.w, init_box_.h};
            r.box = clip_box(held, frame.height, frame.width, 10.0);
        }
    }
    state_ = r.box;
    r.width = frame.width;
    r.height = frame.height;
    if (r.exit) r.state = TrackState::Exited;
    else if (r.held || r.non_finite) r.state = TrackState::Held;
    frames_since_measured_ = r.measured() ? 0 : frames_since_measured_ + 1;
    r.frames_since_measured = frames_since_measured_;
    r.exit_event = r.exit && !exit_flag_;
    r.return_event = !r.exit && exit_flag_;
    exit_flag_ = r.exit;
    // A forced update (replay, bench) happens even on a held frame; the confidence rule does not.
    const bool update = !r.non_finite &&
                        (rule == kUpdateForced ||
                         (rule == kUpdateByConfidence && !r.held && r.frame % c.update_interval == 0 &&
                          r.conf > c.update_threshold));
    r.ood_ms = net_.last_ood_ms();
    if (update) {
        const auto t2 = std::chrono::steady_clock::now();
        set_template(frame, r.box, 1);
        r.template_updated = true;
        r.template_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t2).count();
    }
    r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

}  // namespace exot
