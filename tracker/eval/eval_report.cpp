#include "tracker/eval/eval_report.h"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "tracker/eval/box_metrics.h"
#include "tracker/eval/eval_files.h"
#include "tracker/io/png_writer.h"
#include "tracker/io/text_file.h"
#include "tracker/viz/exit_plot.h"
#include "tracker/viz/line_plot.h"

namespace exot {
namespace fs = std::filesystem;
namespace {

// A success plot of one red curve.
void write_success_plot(const std::string& path, const std::string& title, const std::vector<double>& success,
                        const char* label) {
    LinePlot p;
    p.title = title;
    p.x_label = "OVERLAP THRESHOLD";
    p.y_label = "SUCCESS RATE";
    p.series.push_back(PlotSeries{overlap_thresholds(), success, Rgb{200, 40, 40}, label});
    write_png(path, render_line_plot(p));
}

// Plot file names keep the sequence's sub-folder ("P01/P01-..." -> plots/P01/P01-..._exit.png).
void write_sequence_plots(const std::string& out, const Sequence& seq, const SequenceRun& run, const SequenceEval& e) {
    const std::string base = out + "/plots/" + seq.name;
    std::error_code ec;
    fs::create_directories(fs::path(base).parent_path(), ec);
    if (run.init_frame < seq.size()) {
        ExitPlotData d;
        d.threshold = run.fingerprint.settings.exit_threshold;
        for (size_t i = run.init_frame; i < seq.size(); ++i) {
            d.frame.push_back(static_cast<int>(i));
            d.score_perturbed.push_back(run.score_perturbed[i]);
            d.score_avg.push_back(run.score_avg[i]);
            d.exit.push_back(run.exit[i] == 1);
            d.present.push_back(seq.present(i) ? 1 : 0);
        }
        write_png(base + "_exit.png", render_exit_plot(d, 900, 360));
    }
    if (e.box.visible > 0) {
        char label[64];
        std::snprintf(label, sizeof label, "EXOT AUC %.1f", 100 * e.box.auc);
        write_success_plot(base + "_success.png", "SUCCESS PLOT " + seq.name, e.box.success, label);
    }
}

void write_overall_success_plot(const std::string& out, const EvalSummary& s) {
    if (s.box.visible == 0) return;
    char label[64];
    std::snprintf(label, sizeof label, "EXOT AUC %.1f (%zu SEQUENCES)", 100 * s.box.auc, s.sequences.size());
    std::error_code ec;
    fs::create_directories(out + "/plots", ec);
    write_success_plot(out + "/plots/success.png", "SUCCESS PLOT" + (s.name.empty() ? std::string() : " " + s.name),
                       s.box.success, label);
}

}  // namespace

EvalReport write_eval_report(const std::vector<SequenceJob>& jobs, const std::string& out, bool upstream,
                             bool plots) {
    const BoxMetricsMode mode = upstream ? BoxMetricsMode::Upstream : BoxMetricsMode::Standard;
    EvalReport report;
    std::vector<SequenceEval> everything;
    for (const SequenceJob& j : jobs) {
        std::vector<SequenceEval> evals;
        for (const Sequence* s : j.sequences) {
            const SequenceRun run = read_sequence_run(j.out, s->name, s->size());
            evals.push_back(evaluate_sequence(*s, run, mode));
            if (plots) write_sequence_plots(j.out, *s, run, evals.back());
        }
        for (SequenceEval e : evals) {
            if (jobs.size() > 1) e.name = j.split->name + "/" + e.name;  // unique across splits
            everything.push_back(std::move(e));
        }
        report.splits.push_back(summarize(j.split->name, std::move(evals)));
        const EvalSummary& s = report.splits.back();
        const std::string text = format_sequence_table(s) + "\n" + format_summary(s, upstream);
        write_text_file(j.out + "/summary.txt", text);
        if (plots) write_overall_success_plot(j.out, s);
        report.text += (report.text.empty() ? "" : "\n") + text;
    }
    report.overall = report.splits.size() == 1 ? report.splits[0] : summarize("", everything);
    if (report.splits.size() > 1) {
        const std::string text = "all splits together:\n" + format_summary(report.overall, upstream);
        write_text_file(out + "/summary.txt", text);
        report.text += "\n" + text;
    }
    return report;
}

}  // namespace exot
