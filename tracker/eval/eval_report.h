// The report of `exot eval`, from the result files on disk: per split the evaluation of every
// sequence, OUT[/split]/summary.txt (the sequence table and the Table II-shaped summary),
// the plots (plots/<seq>_exit.png, plots/<seq>_success.png, plots/success.png), and with
// several splits OUT/summary.txt for all of them together.
#pragma once

#include <string>
#include <vector>

#include "tracker/eval/eval_summary.h"
#include "tracker/eval/sequence_jobs.h"

namespace exot {

struct EvalReport {
    std::vector<EvalSummary> splits;  // one per job
    EvalSummary overall;              // the only split, or all splits together
    std::string text;                 // what the summary files hold, for stdout
};

// `upstream`: upstream EXOT's analysis (BoxMetricsMode::Upstream and its exit metrics).
// Throws std::runtime_error naming a missing or malformed result file, or a file it cannot write.
EvalReport write_eval_report(const std::vector<SequenceJob>& jobs, const std::string& out, bool upstream,
                             bool plots);

}  // namespace exot
