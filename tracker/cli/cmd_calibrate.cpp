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
#include "tracker/io/atomic_file.h"
#include "tracker/io/options_file.h"
#include "tracker/io/output_paths.h"

namespace exot {
namespace {

const char* kCalibrateUsage =
    "usage: exot calibrate --weights W.exot --data DIR [--data DIR ...] [--epsilons E1,E2,...] [--halve]\n"
    "                      [--exit-window W] [--exit-hold 0|1] [--target-tpr F] [--out options.txt] [--threads N]\n"
    "                      [--precision fp32|bf16|fp32-fast|bf16-fast|int8]\n"
    "\n"
    "Each DIR is a sequence folder (frames in DIR/img/ or DIR itself, one x,y,w,h line per frame in\n"
    "groundtruth_rect.txt or groundtruth.txt; w or h <= 0, -1,-1,-1,-1 or NaN = target absent) or a\n"
    "TREK-150 root holding such folders (one level of grouping allowed). Every sequence is tracked from\n"
    "its first visible ground-truth box, with the tracker settings track and eval use: the weights\n"
    "file's exit_hold (the hold of the search state on frames scored below its exit_threshold)\n"
    "unless --exit-hold 0|1 overrides it. The options file records exit_hold and, with the hold on,\n"
    "hold_threshold = the threshold the hold compared with, so track and eval see the same frames.\n"
    "\n"
    "1. epsilon: for each value of --epsilons (default 0.0025,0.005,0.01,0.02,0.04,0.08) the mean of\n"
    "   S(x_hat) over the visible frames of each sequence, averaged over sequences; epsilon* = the\n"
    "   value with the highest mean (ODIN's rule; upstream's 'min of -max f'' is the same argmax).\n"
    "   Default: epsilon* is used as found. --halve divides it by 2 as upstream's run_epsilon does,\n"
    "   a heuristic of theirs that leaves the picked value untested; use it to reproduce upstream.\n"
    "2. phi: with epsilon*, the largest threshold that keeps >= 95% (--target-tpr) of the visible frames' moving\n"
    "   average of S(x_hat) (window --exit-window, default the weights file's) at or above it, so\n"
    "   the tracker (exit = average < phi) stays on the target in 95% of visible frames.\n"
    "3. reports AUROC and FPR at 95% TPR of per-frame S(x_hat), TPR/FPR of the moving average at\n"
    "   phi, and upstream's own numbers (its swapped sets: its AUROC is near 0 for a good detector).\n"
    "--out writes odin_epsilon, exit_threshold and exit_window as 'key = value' lines for\n"
    "'exot track --config FILE'.\n"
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

}  // namespace

int cmd_calibrate(int argc, char** argv) {
    CliArgs a(argc, argv, {"weights", "data", "epsilons", "exit-window", "exit-hold", "out", "threads", "target-tpr",
                           "precision"}, {"halve", "help"});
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
    std::printf("tracker settings: exit_hold %d%s, exit window %d\n", hold,
                hold_opt >= 0 ? " (--exit-hold)" : " (the weights file's)", window);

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

    const std::vector<SequenceScores>& final_runs = passes.at(choice.epsilon);
    const ExitThresholdChoice t = choose_exit_threshold(final_runs, target_tpr);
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
    std::printf("  phi = %.6g: %s of visible frames' moving average >= phi (target %s); FPR at phi %s "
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
        // The hold compared with the file's threshold while the frames were tracked; keeping it
        // there makes track and eval follow exactly the trajectories phi was placed on (holding
        // at phi instead would change them, and phi with them).
        if (hold) o.hold_threshold = weights->cfg.exit_threshold;
        char comment[512];
        std::snprintf(comment, sizeof comment,
                      "exot calibrate: %zu sequences, %zu frames (%zu absent)%s\n"
                      "per-frame S(x_hat) AUROC %s, FPR at 95%% TPR %s; moving average at phi: TPR %s, FPR %s",
                      seqs.size(), frames, frames - visible, halve ? ", epsilon halved" : "", fmt(t.auroc).c_str(),
                      fmt(t.at_tpr95.fpr).c_str(), fmt(t.at_phi.tpr).c_str(), fmt(t.at_phi.fpr).c_str());
        write_options_file(a.str("out"), o, comment);
        std::printf("wrote %s (odin_epsilon, exit_threshold, exit_window, exit_hold%s) for 'exot track --config'\n",
                    a.str("out").c_str(), hold ? ", hold_threshold" : "");
    }
    return 0;
}

}  // namespace exot
