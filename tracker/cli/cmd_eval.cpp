// `exot eval`: run the tracker over a benchmark in its published layout, write the
// per-sequence results in the toolkits' format, then compute and report the metrics as the
// benchmarks and the EXOT paper do (tracker/eval/box_metrics.h, tracker/eval/eval_summary.h).
//
// --jobs N runs the sequences in N child processes of this same binary, each given a
// --sequences subset and the same OUT; the parent then reads every sequence's files back, so
// the summary is computed the same way (from the same files) whatever N is.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/thread_pool.h"
#include "tracker/cli/args.h"
#include "tracker/cli/commands.h"
#include "tracker/cli/tracker_options.h"
#include "tracker/eval/benchmark_layout.h"
#include "tracker/eval/eval_progress.h"
#include "tracker/eval/eval_report.h"
#include "tracker/eval/job_pool.h"
#include "tracker/eval/sequence_jobs.h"
#include "tracker/io/text_file.h"

namespace exot {
namespace {

const char* kEvalUsage =
    "usage: exot eval --weights W.exot --dataset trek150|rmot --root DIR --out DIR [--sequences LIST]\n"
    "                 [--jobs N] [--json FILE] [--upstream-compatible] [--threads N] [--config OPTIONS.txt]\n"
    "                 [--epsilon E] [--exit-window W] [--exit-threshold PHI] [--exit-hold 0|1] [--no-odin]\n"
    "                 [--no-plots] [--resume] [--precision fp32|bf16|int8]\n"
    "\n"
    "Tracks every sequence from its first visible ground-truth box and writes, per sequence,\n"
    "OUT/<seq>.txt (x,y,w,h per frame), OUT/<seq>_scores.txt (conf,score,score_perturbed,score_avg,exit\n"
    "per frame), OUT/times/<seq>_time.txt and OUT/plots/<seq>_exit.png, <seq>_success.png; then\n"
    "OUT/summary.txt and the report on stdout: AUC, OP50, OP75, precision@20px, P_norm, the TREK-150\n"
    "toolkit's SS/NPS/GSR, and the exit metrics (AUROC, FPR at 95% TPR, TPR/FPR of the exit decision)\n"
    "for EXOT's ODIN score and the STARK baseline (confidence > 0.5), in the shape of the paper's Table II.\n"
    "--dataset rmot: a root with auto/ and human/ folders is evaluated as both splits (OUT/auto, OUT/human).\n"
    "--sequences a,b,... or @FILE (one name per line): only those sequences.\n"
    "--jobs N: N child processes, each with --threads / N threads.\n"
    "--json FILE: the summary, overall and per sequence (fractions in 0..1).\n"
    "--resume: keep the sequences that already have complete results in OUT (the toolkits' 'found\n"
    "results, skipping'), track only the others; the summary covers all.\n"
    "--upstream-compatible: upstream EXOT's analysis reproduced, quirks included (see README, Evaluation).";

}  // namespace

int cmd_eval(int argc, char** argv) {
    CliArgs a(argc, argv,
              {"weights", "dataset", "root", "out", "sequences", "jobs", "json", "threads", "config", "epsilon",
               "exit-window", "exit-threshold", "exit-hold", "progress-file", "precision"},
              {"upstream-compatible", "no-plots", "no-odin", "resume", "child", "help"});
    if (a.flag("help")) {
        std::puts(kEvalUsage);
        return 0;
    }
    if (!a.positional().empty()) throw UsageError("unexpected argument '" + a.positional()[0] + "'");
    const std::string weights_path = a.required("weights"), dataset = a.required("dataset"), root = a.required("root"),
                      out = a.required("out");
    Benchmark bench;
    try {
        bench = parse_benchmark(dataset);
    } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--dataset: ") + e.what());
    }
    const int jobs = a.integer("jobs", 1, 1, 256);
    const int threads = a.integer("threads", default_threads(), 1, 256);
    const TrackerOptions opt = tracker_options(a);
    const Precision precision = precision_option(a);
    const bool upstream = a.flag("upstream-compatible"), child = a.flag("child");

    std::vector<DatasetSplit> splits = read_benchmark(bench, root);
    std::vector<SequenceJob> work;  // the selection, per split, in dataset order
    try {
        const std::vector<std::string> wanted =
            a.has("sequences") ? parse_sequence_selection(a.str("sequences")) : std::vector<std::string>{};
        work = select_sequence_jobs(splits, out, wanted, root);
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec) throw std::runtime_error(out + ": cannot create the output folder (" + ec.message() + ")");

    if (child) {
        set_num_threads(threads);
        run_jobs_in_process(ExotWeights::load(weights_path, precision), opt, work, a.str("progress-file"), false);
        return 0;
    }

    // What still has to run: everything, or with --resume the sequences without complete results.
    std::vector<SequenceJob> todo = work;
    const size_t reused = a.flag("resume") ? drop_completed_sequences(todo) : 0;
    if (reused)
        std::fprintf(stderr, "exot eval: --resume: %zu sequences already have results in %s\n", reused, out.c_str());
    const size_t n_todo = job_sequences(todo).size();
    const size_t n_jobs = std::min<size_t>(static_cast<size_t>(jobs), std::max<size_t>(1, n_todo));
    const auto t0 = std::chrono::steady_clock::now();
    if (n_jobs <= 1) {
        set_num_threads(threads);
        if (n_todo) run_jobs_in_process(ExotWeights::load(weights_path, precision), opt, todo, "", true);
    } else {
        std::vector<std::string> base = {"eval", "--weights", weights_path, "--dataset", benchmark_name(bench)};
        for (const char* k : {"config", "epsilon", "exit-window", "exit-threshold", "exit-hold", "precision"})
            if (a.has(k)) base.push_back(std::string("--") + k), base.push_back(a.str(k));
        if (a.flag("no-odin")) base.push_back("--no-odin");
        run_jobs_in_children(base, todo, n_jobs, threads, out);
    }
    const double wall = seconds_since(t0);

    // The summary, from the files on disk in both cases.
    const EvalReport report = write_eval_report(work, out, upstream, !a.flag("no-plots"));
    std::fputs(report.text.c_str(), stdout);
    std::printf("tracked %zu sequences in %s (%zu job%s)%s -> %s\n", n_todo, clock_text(wall).c_str(), n_jobs,
                n_jobs == 1 ? "" : "s", reused ? (", " + std::to_string(reused) + " reused (--resume)").c_str() : "",
                out.c_str());
    if (a.has("json")) {
        write_text_file(a.str("json"), eval_json(benchmark_name(bench), upstream, report.overall, report.splits));
        std::printf("wrote %s\n", a.str("json").c_str());
    }
    return 0;
}

}  // namespace exot
