#include "tracker/eval/eval_summary.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "tracker/eval/exit_metrics.h"
#include "tracker/io/json_writer.h"

namespace exot {
namespace {

// Separation of present from absent frames by `scores` (NaN scores are left out) and the
// rates of a binary decision.
ExitRates exit_rates(const std::vector<double>& scores, const std::vector<bool>& present,
                     const std::vector<bool>& called_present, BoxMetricsMode mode) {
    ExitRates r;
    std::vector<double> sp, sa;
    size_t keep_p = 0, keep_a = 0;
    for (size_t i = 0; i < present.size(); ++i) {
        (present[i] ? r.present : r.absent) += 1;
        (present[i] ? keep_p : keep_a) += called_present[i];
        if (!std::isnan(scores[i])) (present[i] ? sp : sa).push_back(scores[i]);
    }
    if (r.present) r.tpr = static_cast<double>(keep_p) / static_cast<double>(r.present);
    if (r.absent) r.fpr = static_cast<double>(keep_a) / static_cast<double>(r.absent);
    if (mode != BoxMetricsMode::Standard) {
        const UpstreamOodMetrics u = upstream_fpr_auroc(sp, sa);
        r.auroc = u.auroc;
        r.fpr95 = 1.0 - u.tnr;
    } else {
        r.auroc = auroc(sp, sa);
        r.fpr95 = fpr_at_tpr(sp, sa, 0.95).fpr;
    }
    return r;
}

// Mean over the sequences with both kinds of frames, each field over its finite values.
ExitRates mean_rates(const std::vector<const ExitRates*>& v) {
    ExitRates m;
    double sum[4] = {0, 0, 0, 0};
    size_t n[4] = {0, 0, 0, 0};
    for (const ExitRates* r : v) {
        m.present += r->present;
        m.absent += r->absent;
        const double f[4] = {r->auroc, r->fpr95, r->tpr, r->fpr};
        for (int k = 0; k < 4; ++k)
            if (std::isfinite(f[k])) sum[k] += f[k], ++n[k];
    }
    double* out[4] = {&m.auroc, &m.fpr95, &m.tpr, &m.fpr};
    for (int k = 0; k < 4; ++k) *out[k] = n[k] ? sum[k] / static_cast<double>(n[k]) : NAN;
    return m;
}

std::string pct(double v, int width = 7) {
    char buf[32];
    if (std::isnan(v))
        std::snprintf(buf, sizeof buf, "%*s", width, "n/a");
    else
        std::snprintf(buf, sizeof buf, "%*.1f", width, 100.0 * v + 0.0);
    return buf;
}

std::string fixed(double v, const char* f = "%.3f") {
    if (std::isnan(v)) return "n/a";
    char buf[32];
    std::snprintf(buf, sizeof buf, f, v + 0.0);
    return buf;
}

// --- the JSON summary ------------------------------------------------------------------

// 10 significant digits, and "0" for a negative zero.
std::string summary_number(double v) { return json_number(v + 0.0, 10); }

std::string json_curve(const std::vector<double>& c) {
    std::string o = "[";
    for (size_t i = 0; i < c.size(); ++i) o += (i ? ", " : "") + summary_number(c[i]);
    return o + "]";
}

// The metric fields shared by a sequence and a summary, as "key": value lines.
std::string json_metrics(const BoxMetrics& b, const BoxMetrics& sb, const Trek150Scores& t, const ExitRates& e,
                         const ExitRates& s, const std::string& ind) {
    std::string o;
    auto field = [&](const std::string& k, const std::string& v) { o += ind + json_string(k) + ": " + v + ",\n"; };
    field("frames", std::to_string(b.frames));
    field("visible", std::to_string(b.visible));
    field("present_tracked", std::to_string(e.present));
    field("absent_tracked", std::to_string(e.absent));
    field("auc", summary_number(b.auc));
    field("op50", summary_number(b.op50));
    field("op75", summary_number(b.op75));
    field("precision", summary_number(b.precision20));
    field("norm_precision", summary_number(b.norm_precision20));
    field("ss", summary_number(t.ss));
    field("nps", summary_number(t.nps));
    field("gsr", summary_number(t.gsr));
    field("auroc", summary_number(e.auroc));
    field("fpr", summary_number(e.fpr95));
    field("tpr_at_phi", summary_number(e.tpr));
    field("fpr_at_phi", summary_number(e.fpr));
    o += ind + "\"stark\": {\"auroc\": " + summary_number(s.auroc) + ", \"fpr\": " + summary_number(s.fpr95) +
         ", \"tpr_at_decision\": " + summary_number(s.tpr) + ", \"fpr_at_decision\": " + summary_number(s.fpr) +
         ", \"auc\": " + summary_number(sb.auc) + ", \"op75\": " + summary_number(sb.op75) +
         ", \"norm_precision\": " + summary_number(sb.norm_precision20) + "},\n";
    field("success_curve", json_curve(b.success));
    field("precision_curve", json_curve(b.precision));
    field("norm_precision_curve", json_curve(b.norm_precision));
    field("gsr_curve", json_curve(t.gsr_curve));
    return o;
}

std::string json_summary_body(const EvalSummary& s, const std::string& ind) {
    std::string o = ind + "\"overall\": {\n";
    o += json_metrics(s.box, s.stark_box, s.trek, s.exot, s.stark, ind + "  ");
    o += ind + "  \"sequences\": " + std::to_string(s.sequences.size()) + ",\n";
    o += ind + "  \"exit_sequences\": " + std::to_string(s.exit_sequences) + ",\n";
    o += ind + "  \"fps\": " + summary_number(s.fps()) + "\n";
    o += ind + "},\n" + ind + "\"sequences\": {";
    for (size_t i = 0; i < s.sequences.size(); ++i) {
        const SequenceEval& q = s.sequences[i];
        o += (i ? ",\n" : "\n") + ind + "  " + json_string(q.name) + ": {\n";
        o += json_metrics(q.box, q.stark_box, q.trek, q.exot, q.stark, ind + "    ");
        o += ind + "    \"exit_threshold\": " + summary_number(q.exit_threshold) + ",\n";
        o += ind + "    \"fps\": " + summary_number(q.seconds > 0 ? static_cast<double>(q.tracked) / q.seconds : NAN) +
             "\n" + ind + "  }";
    }
    o += (s.sequences.empty() ? "}" : "\n" + ind + "}");
    return o;
}

}  // namespace

SequenceEval evaluate_sequence(const Sequence& seq, const SequenceRun& run, BoxMetricsMode mode) {
    if (run.size() != seq.size())
        throw std::runtime_error("sequence " + seq.name + ": " + std::to_string(run.size()) + " results for " +
                                 std::to_string(seq.size()) + " frames");
    SequenceEval e;
    e.name = seq.name;
    e.frames = seq.size();
    e.exit_threshold = run.fingerprint.settings.exit_threshold;
    try {
        e.box = sequence_box_metrics(run.boxes, seq.ground_truth, mode);
        e.stark_box = mode == BoxMetricsMode::Standard
                          ? e.box
                          : sequence_box_metrics(run.boxes, seq.ground_truth, BoxMetricsMode::UpstreamAllFrames);
        e.trek = trek150_scores(run.boxes, seq.ground_truth);
    } catch (const std::exception& ex) {
        throw std::runtime_error("sequence " + seq.name + ": " + ex.what());
    }
    std::vector<double> odin, conf;
    std::vector<bool> present, exot_keeps, stark_keeps;
    for (size_t i = run.init_frame + 1; i < run.size(); ++i) {
        if (run.exit[i] < 0) continue;
        ++e.tracked;
        e.seconds += run.seconds[i];
        odin.push_back(run.score_perturbed[i]);
        // Upstream scores its STARK runs' exit on the decision itself (results_new).
        conf.push_back(mode == BoxMetricsMode::Standard ? run.conf[i] : run.conf[i] > kStarkConfidenceThreshold ? 1 : 0);
        present.push_back(seq.present(i));
        exot_keeps.push_back(run.exit[i] == 0);
        stark_keeps.push_back(run.conf[i] > kStarkConfidenceThreshold);
    }
    e.exot = exit_rates(odin, present, exot_keeps, mode);
    e.stark = exit_rates(conf, present, stark_keeps, mode);
    return e;
}

EvalSummary summarize(const std::string& name, std::vector<SequenceEval> sequences) {
    EvalSummary s;
    s.name = name;
    s.sequences = std::move(sequences);
    std::vector<BoxMetrics> boxes, stark_boxes;
    std::vector<Trek150Scores> trek;
    std::vector<const ExitRates*> exot, stark;
    for (const SequenceEval& q : s.sequences) {
        boxes.push_back(q.box);
        stark_boxes.push_back(q.stark_box);
        trek.push_back(q.trek);
        s.frames += q.frames;
        s.tracked += q.tracked;
        s.seconds += q.seconds;
        if (q.exot.present > 0 && q.exot.absent > 0) {
            exot.push_back(&q.exot);
            stark.push_back(&q.stark);
        }
    }
    s.box = average_box_metrics(boxes);
    s.stark_box = average_box_metrics(stark_boxes);
    s.trek = average_trek150_scores(trek);
    s.exit_sequences = exot.size();
    s.exot = mean_rates(exot);
    s.stark = mean_rates(stark);
    size_t absent = 0, present = 0;
    for (const SequenceEval& q : s.sequences) present += q.exot.present, absent += q.exot.absent;
    s.exot.present = s.stark.present = present;
    s.exot.absent = s.stark.absent = absent;
    return s;
}

std::string format_summary(const EvalSummary& s, bool upstream) {
    std::string o;
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "%s%zu sequences, %zu frames (%zu tracked after initialisation: %zu with the target in view, %zu "
                  "absent); exit metrics averaged over the %zu sequences with absent frames%s\n",
                  s.name.empty() ? "" : ("[" + s.name + "] ").c_str(), s.sequences.size(), s.frames, s.tracked,
                  s.exot.present, s.exot.absent, s.exit_sequences,
                  upstream ? " (upstream-compatible computations)" : "");
    o += buf;
    o += "method                    FPR@95%TPR   AUROC     AUC    OP75  P_norm   (percent)\n";
    auto row = [&](const char* label, const ExitRates& r, const BoxMetrics& b) {
        o += std::string(label) + pct(r.fpr95, 10) + pct(r.auroc, 9) + pct(b.auc, 8) + pct(b.op75, 8) +
             pct(b.norm_precision20, 8) + "\n";
    };
    row("STARK (conf > 0.5)      ", s.stark, s.stark_box);
    row("EXOT (ODIN score)       ", s.exot, s.box);
    o += "  (one run: both rows share the boxes; they differ in the presence score and the exit decision)\n";
    if (upstream)
        o += "  (upstream's analysis: STARK's box columns over every frame (exclude_invalid_frames=False) and its\n"
             "   FPR/AUROC on the decision conf > 0.5 (results_new); EXOT's over the visible frames)\n";
    double phi = NAN;
    for (const SequenceEval& q : s.sequences)
        if (std::isfinite(q.exit_threshold)) phi = q.exit_threshold;
    std::snprintf(buf, sizeof buf,
                  "exit decision (target called present): EXOT average >= phi%s: TPR %s%%, FPR %s%%; STARK conf > 0.5: "
                  "TPR %s%%, FPR %s%%\n",
                  std::isfinite(phi) ? (" = " + fixed(phi, "%.4g")).c_str() : "", pct(s.exot.tpr, 0).c_str(),
                  pct(s.exot.fpr, 0).c_str(), pct(s.stark.tpr, 0).c_str(), pct(s.stark.fpr, 0).c_str());
    o += buf;
    std::snprintf(buf, sizeof buf, "boxes: AUC %s%%, OP50 %s%%, OP75 %s%%, precision@20px %s%%, P_norm@0.20 %s%%\n",
                  pct(s.box.auc, 0).c_str(), pct(s.box.op50, 0).c_str(), pct(s.box.op75, 0).c_str(),
                  pct(s.box.precision20, 0).c_str(), pct(s.box.norm_precision20, 0).c_str());
    o += buf;
    std::snprintf(buf, sizeof buf, "TREK-150 toolkit: SS %s, NPS %s, GSR %s\n", fixed(s.trek.ss).c_str(),
                  fixed(s.trek.nps).c_str(), fixed(s.trek.gsr).c_str());
    o += buf;
    if (std::isfinite(s.fps())) {
        std::snprintf(buf, sizeof buf, "speed: %.2f fps (compute per tracked frame)\n", s.fps());
        o += buf;
    }
    return o;
}

std::string format_sequence_table(const EvalSummary& s) {
    size_t w = 8;
    for (const SequenceEval& q : s.sequences) w = std::max(w, q.name.size());
    std::string o;
    char buf[512];
    std::snprintf(buf, sizeof buf, "%-*s %6s %6s %6s %6s %6s %6s %6s %6s %6s %6s %6s %6s %6s %6s\n", int(w), "sequence",
                  "frames", "absent", "AUC", "OP50", "OP75", "Prec", "Pnorm", "SS", "NPS", "GSR", "AUROC", "FPR95",
                  "TPRphi", "FPRphi");
    o += buf;
    for (const SequenceEval& q : s.sequences) {
        std::snprintf(buf, sizeof buf, "%-*s %6zu %6zu%s%s%s%s%s%s%s%s%s%s%s%s\n", int(w), q.name.c_str(), q.frames,
                      q.frames - q.box.visible, pct(q.box.auc).c_str(), pct(q.box.op50).c_str(),
                      pct(q.box.op75).c_str(), pct(q.box.precision20).c_str(), pct(q.box.norm_precision20).c_str(),
                      pct(q.trek.ss).c_str(), pct(q.trek.nps).c_str(), pct(q.trek.gsr).c_str(),
                      pct(q.exot.auroc).c_str(), pct(q.exot.fpr95).c_str(), pct(q.exot.tpr).c_str(),
                      pct(q.exot.fpr).c_str());
        o += buf;
    }
    return o;
}

std::string eval_json(const std::string& dataset, bool upstream, const EvalSummary& all,
                      const std::vector<EvalSummary>& splits) {
    std::string o = "{\n  \"dataset\": " + json_string(dataset) +
                    ",\n  \"mode\": " + json_string(upstream ? "upstream-compatible" : "standard") + ",\n";
    o += json_summary_body(all, "  ");
    if (splits.size() > 1) {
        o += ",\n  \"splits\": {";
        for (size_t i = 0; i < splits.size(); ++i) {
            o += (i ? ",\n" : "\n") + std::string("    ") + json_string(splits[i].name) + ": {\n";
            o += json_summary_body(splits[i], "      ") + "\n    }";
        }
        o += "\n  }";
    }
    return o + "\n}\n";
}

}  // namespace exot
