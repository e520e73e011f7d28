// Two precisions of the seed-1 ST50 side by side on clip_a, both replayed on the reference's crop
// states and template updates so that every frame sees the same crop in both: what the drift
// tests of bf16, Winograd and int8 share. Each frame is CHECKed against the bounds given; the
// worst figures come back (and are printed as one line) for the caller's own checks.
#pragma once

#include "tracker/model/precision.h"

namespace exot_test {

struct DriftBounds {
    double feature;  // relative L2 of the bottleneck feature of the search crop
    double score;    // |score - base score| / max(1, |base score|), for S(x) and S(x_hat)
};

struct DriftReport {
    int frames = 0, exit_same = 0;
    double feature = 0, score = 0, perturbed = 0;  // the worst frame's, in the units of DriftBounds
    double box_max = 0, box_mean = 0, conf_max = 0;  // reported, not bounded (see the callers)
};

// Replays every reference frame of clip_a with `base` and `test`; CHECKs on every frame that the
// feature and both scores are within `bounds`, that the perturbed score is finite and that the
// exit decision is the same.
DriftReport compare_on_clip_a(exot::Precision base, exot::Precision test, const DriftBounds& bounds);

}  // namespace exot_test
