// `exot eval --sweep KEY=V1,V2,... [--sweep KEY=...]`: one evaluation per combination of the
// values (the first --sweep varies slowest), each in OUT/<setting>/ with its own summary,
// and a table across them in OUT/sweep.txt, so a Table II row and its sensitivity to the
// settings come from one command. Keys: epsilon, exit_threshold, exit_window, exit_hold
// ('-' may stand for '_').
#pragma once

#include <string>
#include <vector>

#include "tracker/core/tracking_loop.h"
#include "tracker/eval/eval_summary.h"

namespace exot {

struct SweepSetting {
    std::string label;  // "epsilon=0.0025,exit_threshold=0.5": also its folder's name
    std::vector<std::pair<std::string, double>> values;
};

// The combinations of the --sweep arguments; std::invalid_argument for an unknown key, a key
// given twice, an empty or non-numeric value, or a value out of the option's range.
std::vector<SweepSetting> parse_sweep(const std::vector<std::string>& specs);

// `base` with the setting's values in place of the options of the same names.
TrackerOptions apply_sweep_setting(TrackerOptions base, const SweepSetting& s);

// One line per setting: its label, then AUC, OP75, P_norm, the EXOT row's FPR@95%TPR, AUROC
// and decision TPR/FPR, and the STARK row's FPR@95%TPR and AUROC (percent).
std::string format_sweep_table(const std::vector<SweepSetting>& settings, const std::vector<EvalSummary>& results,
                               bool upstream);

}  // namespace exot
