// A reduced precision against fp32 on trained weights: the demo model (models/exot-s.exot) over
// the held-out sequences of data/demo. Free-running trajectories of two precisions part ways at
// the first frame whose crop rounds differently, so the tested precision is replayed on the fp32
// run's crop states and template updates (track_from) and each frame's box and scores compared.
// What the bf16 and int8 demo drift tests share; each applies its own bounds.
#pragma once

#include <cstddef>

#include "tracker/model/precision.h"

namespace exot_test {

struct DemoDrift {
    size_t frames = 0, exit_differs = 0, box_over_1px = 0;
    double box_median = 0, box_p95 = 0, box_worst = 0;  // px; held frames count as 0 (no prediction)
    // |score - fp32 score| / max(1, |fp32 score|): S(x) and S(x_hat)
    double plain_median = 0, plain_worst = 0;
    double perturbed_median = 0, perturbed_p95 = 0, perturbed_worst = 0;
    // The benchmark figures of both precisions on the same crops (mean over the sequences, as
    // exot eval averages them): box AUC, and exit AUROC of S(x_hat) per frame. Free-running,
    // a sequence whose trajectories part moves these by points in either direction whatever
    // the precision; replayed, what moves them is the arithmetic alone.
    double auc_fp32 = 0, auc_test = 0, auroc_fp32 = 0, auroc_test = 0;
};

// Runs the replay and prints the figures as one line (doctest MESSAGE).
DemoDrift demo_drift_against_fp32(exot::Precision test);

}  // namespace exot_test
