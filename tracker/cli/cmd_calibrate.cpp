// `exot calibrate`: choose the ODIN step epsilon and the exit threshold phi on annotated
// sequences, report how well the exit score separates visible from absent frames, and write
// the options file that `exot track --config` reads.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "engine/thread_pool.h"
#include "tracker/cli/commands.h"
#include "tracker/cli/args.h"
#include "tracker/cli/tracker_options.h"
#include "tracker/eval/dataset.h"
#include "tracker/eval/epsilon_search.h"
#include "tracker/eval/exit_rule_replay.h"
#include "tracker/io/atomic_file.h"
#include "tracker/io/options_file.h"
#include "tracker/io/output_paths.h"

namespace exot {
namespace {

const char* kCalibrateUsage =
    "usage: exot calibrate --weights W.exot --data DIR [--data DIR ...] [--epsilons E1,E2,...] [--halve]\n"
    "                      [--exit-window W] [--exit-hold 0|1] [--exit-frames-on N] [--exit-frames-off N]\n"
    "                      [--rounds N] [--target-tpr F] [--out options.txt] [--threads N]\n"
    "                      [--precision fp32|bf16|fp32-fast|bf16-fast|int8]\n"
    "\n"
    "Each DIR is a sequence folder (frames in DIR/img/ or DIR itself, one x,y,w,h line per frame in\n"
    "groundtruth_rect.txt or groundtruth.txt; w or h <= 0, -1,-1,-1,-1 or NaN = target absent) or a\n"
    "TREK-150 root holding such folders (one level of grouping allowed). Every sequence is tracked from\n"
    "its first visible ground-truth box, with the tracker settings track and eval use: the weights\n"
    "file's exit_hold (the hold of the search state on frames scored below a threshold) unless\n"
    "--exit-hold 0|1 overrides it.\n"
    "\n"
    "1. epsilon: for each value of --epsilons (default 0.0025,0.005,0.01,0.02,0.04,0.08) the mean of\n"
    "   S(x_hat) over the visible frames of each sequence, averaged over sequences; epsilon* = the\n"
    "   value with the highest mean (ODIN's rule; upstream's 'min of -max f'' is the same argmax),\n"
    "   tracked with the hold at the weights file's exit_threshold.\n"
    "   Default: epsilon* is used as found. --halve divides it by 2 as upstream's run_epsilon does,\n"
    "   a heuristic of theirs that leaves the picked value untested; use it to reproduce upstream.\n"
    "2. phi: with epsilon*, the largest threshold at which the tracker's own exit flag (moving average\n"
    "   of S(x_hat) over --exit-window frames, default the weights file's; hysteresis\n"
    "   --exit-frames-on N / --exit-frames-off N, default 1) calls >= 95% (--target-tpr) of the\n"
    "   visible frames present, pooled over all sequences.\n"
    "   With the hold on, the frames tracked depend on the hold's threshold, so phi is sought as a\n"
    "   fixed point: track holding at the current phi, choose phi again on those runs, repeat until\n"
    "   it no longer changes, at most --rounds N times (default 8; 0: hold at the file's threshold\n"
    "   only), or until a hold comes back (a cycle). Each round is reported on stderr. Every round\n"
    "   pairs a hold with the phi chosen on its runs; the round with the lowest FPR at the target is\n"
    "   kept, and the file records its hold (hold_threshold), so track and eval with the file follow\n"
    "   exactly the runs phi was chosen on and their flag keeps the target TPR on this data.\n"
    "3. reports AUROC and FPR at 95% TPR of per-frame S(x_hat), TPR/FPR of the exit flag at phi\n"
    "   (pooled over frames), and upstream's own numbers (its swapped sets: its AUROC is near 0 for a good detector).\n"
    "--out writes odin_epsilon, exit_threshold, exit_window, exit_hold, hold_threshold and the\n"
    "hysteresis as 'key = value' lines for 'exot track --config FILE' and 'exot eval --config FILE'.\n"
    "--weights W.exot  the model; --data DIR  a sequence folder or a TREK-150 root (repeatable);\n"
    "--threads N  threads of the network (default: the hardware threads); --precision P  the network's\n"
    "arithmetic, as exot track (calibrate with the precision the robot will run: int8 moves the scores).";

const std::vector<double> kDefaultEpsilons = {0.0025, 0.005, 0.01, 0.02, 0.04, 0.08};

std::string fmt(double v, const char* f = "%.4f") {
    if (std::isnan(v)) return "n/a";
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v + 0.0);  // + 0.0: no "-0.0000" for a negative zero
    return buf;
}

// Where phi was placed: the runs (tracked with the hold at hold_threshold) it was chosen on.
struct PhiSearch {
    double hold_threshold = NAN;
    const std::vector<SequenceScores>* runs = nullptr;
    int rounds = 0;            // re-tracking rounds made
    int round = 0;             // the round kept (0: the hold at the file's threshold)
    bool fixed_point = false;  // its phi equals its hold
};

// With the hold on, which frames are tracked depends on the hold's threshold, and phi on the
// frames tracked. Round 0 holds at the file's threshold; round k holds at the phi of round k-1,
// until phi equals the hold it was chosen under (a fixed point: holding at phi gives exactly
// its runs), a hold comes back (a cycle) or the rounds run out. Every round is a consistent
// pair (its hold, the phi chosen on its runs): track and eval with both in the file follow
// those runs and see the target TPR. Of these the one with the lowest pooled FPR at the
// target is kept (the first on ties), a fixed point only when it is no worse.
PhiSearch fixed_point_phi(EpsilonPasses& passes, double epsilon, double file_threshold, const ExitRule& rule,
                          double target_tpr, int max_rounds) {
    struct Round {
        double hold, phi;
        Rates at_phi;
        const std::vector<SequenceScores>* runs;
    };
    std::vector<Round> rounds;
    bool converged = false;
    double hold = file_threshold;
    for (int k = 0; k <= max_rounds; ++k) {
        const std::vector<SequenceScores>& runs = passes.at(epsilon, hold);
        const double phi = choose_decision_threshold(runs, rule, target_tpr);
        const Rates r = pooled_decision_rates(runs, rule, phi);
        rounds.push_back({hold, phi, r, &runs});
        std::fprintf(stderr, "exot calibrate: round %d/%d: hold at %.9g -> phi %.9g (exit flag TPR %.1f%%, FPR %.1f%%)\n",
                     k, max_rounds, hold, phi, 100 * r.tpr, 100 * r.fpr);
        if (phi == hold) {
            std::fprintf(stderr, "exot calibrate: fixed point after %d rounds\n", k);
            converged = true;
            break;
        }
        bool seen = false;
        for (const Round& q : rounds) seen = seen || q.hold == phi;
        if (seen) {
            std::fprintf(stderr, "exot calibrate: phi %.9g was the hold of an earlier round: the rounds cycle\n", phi);
            break;
        }
        hold = phi;
    }
    size_t best = 0;
    for (size_t i = 1; i < rounds.size(); ++i)
        if (rounds[i].at_phi.fpr < rounds[best].at_phi.fpr ||
            (std::isnan(rounds[best].at_phi.fpr) && !std::isnan(rounds[i].at_phi.fpr)))
            best = i;
    if (max_rounds > 0)
        std::fprintf(stderr, "exot calibrate: %skeeping round %zu (hold at %.9g, phi %.9g: the lowest FPR at the target)\n",
                     converged ? "" : "no fixed point; ", best, rounds[best].hold, rounds[best].phi);
    PhiSearch r;
    r.hold_threshold = rounds[best].hold;
    r.runs = rounds[best].runs;
    r.rounds = static_cast<int>(rounds.size()) - 1;
    r.fixed_point = rounds[best].phi == rounds[best].hold;
    r.round = static_cast<int>(best);
    return r;
}

}  // namespace

int cmd_calibrate(int argc, char** argv) {
    CliArgs a(argc, argv, {"weights", "data", "epsilons", "exit-window", "exit-hold", "out", "threads", "target-tpr",
                                 "exit-frames-on", "exit-frames-off", "rounds", "precision"}, {"halve", "help"});
    if (a.flag("help")) {
        std::puts(kCalibrateUsage);
        return 0;
    }
    if (!a.positional().empty()) throw UsageError("unexpected argument '" + a.positional()[0] + "'");
    const std::string weights_path = a.required("weights");
    const std::vector<std::string> data = a.all("data");
    if (data.empty()) throw UsageError("--data DIR is required (a sequence folder or a TREK-150 root)");
    std::vector<double> grid = kDefaultEpsilons;
    if (a.has("epsilons")) {
        grid = parse_number_list(a.str("epsilons"), "--epsilons");
        if (grid.empty()) throw UsageError("--epsilons needs at least one value");
        for (double e : grid)
            if (e < 0) throw UsageError("--epsilons values must be >= 0, got " + fmt(e, "%g"));
    }
    const bool halve = a.flag("halve");
    const double target_tpr = a.has("target-tpr") ? a.number("target-tpr", 0.95) : 0.95;
    if (!(target_tpr > 0 && target_tpr <= 1)) throw UsageError("--target-tpr must be in (0, 1]");
    const int window_opt = a.integer("exit-window", -1, 1, 1 << 20);
    // The same tracker as track and eval: the file's exit_hold unless overridden (with the hold
    // on, the frames tracked depend on the file's exit_threshold, which the hold compares with).
    const int hold_opt = a.integer("exit-hold", -1, 0, 1);
    const int frames_on = a.integer("exit-frames-on", 1, 1, 1 << 20);
    const int frames_off = a.integer("exit-frames-off", 1, 1, 1 << 20);
    const int max_rounds = a.integer("rounds", 8, 0, 100);
    set_num_threads(a.integer("threads", default_threads(), 1, 256));
    if (a.has("out")) {  // before the passes, not after them
        NamedPaths inputs = {{"--weights", weights_path}};
        for (const std::string& d : data) inputs.push_back({"--data", d});
        try {
            refuse_outputs_over_inputs({{"--out", a.str("out")}}, inputs);
        } catch (const std::invalid_argument& e) {
            throw UsageError(e.what());
        }
        require_regular_or_absent(a.str("out"));
    }

    std::vector<Sequence> seqs;
    for (const std::string& d : data)
        for (Sequence& s : read_dataset(d)) seqs.push_back(std::move(s));
    const auto weights = ExotWeights::load(weights_path, precision_option(a));
    const int window = window_opt >= 1 ? window_opt : weights->cfg.exit_window;
    const int hold = hold_opt >= 0 ? hold_opt : (weights->cfg.exit_hold ? 1 : 0);

    EpsilonPasses passes(weights, weights_path, seqs, window, hold);
    const PassFrameCounts counts = count_pass_frames(passes.at(grid[0]));
    for (size_t i : counts.without_visible)
        std::fprintf(stderr, "exot calibrate: note: %s has no visible frame after its first box; "
                             "it does not count for epsilon\n", seqs[i].name.c_str());
    const size_t frames = counts.frames, visible = counts.visible;
    if (visible == 0)
        throw std::runtime_error("no sequence has a visible frame after its first box; nothing to calibrate on");
    std::printf("calibrating %s on %zu sequences: %zu frames tracked after initialisation, %zu visible, %zu absent\n",
                weights_path.c_str(), seqs.size(), frames, visible, frames - visible);
    std::printf("tracker settings: exit_hold %d%s, exit window %d, exit frames on/off %d/%d\n", hold,
                hold_opt >= 0 ? " (--exit-hold)" : " (the weights file's)", window, frames_on, frames_off);

    std::printf("%-10s  %s\n", "epsilon", "mean S(x_hat) over visible frames (mean over sequences)");
    std::vector<double> means;
    for (double eps : grid) {
        means.push_back(mean_visible_score(passes.at(eps)));
        std::printf("%-10g  %s\n", eps, fmt(means.back(), "%.6f").c_str());
        std::fflush(stdout);
    }
    const EpsilonChoice choice = pick_epsilon(grid, means, halve);
    if (halve)
        std::printf("epsilon* = %g (best %g, halved as upstream's run_epsilon)\n", choice.epsilon, choice.best_epsilon);
    else
        std::printf("epsilon* = %g (highest mean; --halve would give %g as upstream)\n", choice.epsilon,
                    choice.best_epsilon / 2);

    const ExitRule rule{window, frames_on, frames_off};
    const double file_threshold = weights->cfg.exit_threshold;
    const PhiSearch search = hold ? fixed_point_phi(passes, choice.epsilon, file_threshold, rule, target_tpr, max_rounds)
                                  : PhiSearch{NAN, &passes.at(choice.epsilon), 0, 0, false};
    const std::vector<SequenceScores>& final_runs = *search.runs;
    const ExitThresholdChoice t = choose_exit_threshold(final_runs, rule, target_tpr);
    if (hold)
        std::printf("hold threshold %.9g (round %d of %d%s%s)\n", search.hold_threshold, search.round, search.rounds,
                    search.round == 0 ? ": the file's exit_threshold" : "",
                    search.fixed_point ? ", a fixed point: phi = the hold" : "");
    std::printf("\nper sequence at epsilon* (upstream = lib/test/evaluation/tracker.py metric on per-frame S(x_hat)):\n");
    std::printf("%-32s %6s %6s %10s %8s %12s %12s %14s\n", "sequence", "frames", "absent", "mean S vis", "AUROC",
                "FPR@95%TPR", "upstream AUC", "upstream thr");
    for (const SequenceScores& s : final_runs) {
        const SequenceSeparation q = sequence_separation(s);
        std::printf("%-32s %6zu %6zu %10s %8s %12s %12s %14s\n", s.name.c_str(), q.frames, q.absent,
                    fmt(q.mean_visible).c_str(), fmt(q.auroc).c_str(), fmt(q.fpr_at_tpr95).c_str(),
                    fmt(q.upstream.auroc).c_str(), fmt(q.upstream.neg_threshold, "%.6g").c_str());
    }

    std::printf("\nall sequences pooled, epsilon* = %g, exit window %d:\n", choice.epsilon, window);
    std::printf("  phi = %.6g: the exit flag calls %s of visible frames present (target %s); FPR at phi %s "
                "(absent frames the tracker would still call visible)\n",
                t.phi, fmt(t.at_phi.tpr * 100, "%.1f%%").c_str(), fmt(target_tpr * 100, "%.4g%%").c_str(),
                fmt(t.at_phi.fpr).c_str());
    std::printf("  per-frame S(x_hat): AUROC %s, FPR at 95%% TPR %s (threshold %s)\n", fmt(t.auroc).c_str(),
                fmt(t.at_tpr95.fpr).c_str(), fmt(t.at_tpr95.threshold, "%.6g").c_str());
    std::printf("  upstream's metric on the same frames (absent frames as its positives, frame order): AUROC %s, "
                "TNR %s, and its threshold choice neg_threshold = %s\n",
                fmt(t.upstream.auroc).c_str(), fmt(t.upstream.tnr).c_str(),
                fmt(t.upstream.neg_threshold, "%.6g").c_str());
    if (!t.has_absent) std::printf("  (no absent frames: AUROC and FPR need some)\n");

    if (a.has("out")) {
        TrackerOptions o;
        o.epsilon = choice.epsilon;
        o.exit_threshold = t.phi;
        o.exit_window = window;
        o.exit_hold = hold;
        o.exit_frames_on = frames_on;
        o.exit_frames_off = frames_off;
        // The threshold the hold compared with while phi's runs were tracked: track and eval
        // with the file then follow exactly those runs.
        if (hold) o.hold_threshold = search.hold_threshold;
        char comment[512];
        std::snprintf(comment, sizeof comment,
                      "exot calibrate: %zu sequences, %zu frames (%zu absent)%s\n"
                      "per-frame S(x_hat) AUROC %s, FPR at 95%% TPR %s; exit flag at phi, pooled over frames: TPR %s, FPR %s"
                      " (target TPR %s)",
                      seqs.size(), frames, frames - visible, halve ? ", epsilon halved" : "", fmt(t.auroc).c_str(),
                      fmt(t.at_tpr95.fpr).c_str(), fmt(t.at_phi.tpr).c_str(), fmt(t.at_phi.fpr).c_str(),
                      fmt(target_tpr, "%g").c_str());
        write_options_file(a.str("out"), o, comment);
        std::printf("wrote %s (odin_epsilon, exit_threshold, exit_window, exit_hold%s) for 'exot track --config'\n",
                    a.str("out").c_str(), hold ? ", hold_threshold" : "");
    }
    return 0;
}

}  // namespace exot
