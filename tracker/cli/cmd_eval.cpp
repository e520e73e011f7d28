// `exot eval`: run the tracker over a benchmark in its published layout, write the
// per-sequence results in the toolkits' format, then compute and report the metrics as the
// benchmarks and the EXOT paper do (tracker/eval/box_metrics.h, tracker/eval/eval_summary.h).
//
// --jobs N runs the sequences in N child processes of this same binary, each given a
// --sequences subset and the same OUT; the parent then reads every sequence's files back, so
// the summary is computed the same way (from the same files) whatever N is. --shard K/N
// tracks one part and writes no summary; --merge OUT computes it from the parts' files
// (tracker/eval/eval_shards.h, eval_merge.h). --sweep repeats all of it per setting.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/thread_pool.h"
#include "tracker/cli/args.h"
#include "tracker/cli/commands.h"
#include "tracker/cli/tracker_options.h"
#include "tracker/eval/benchmark_layout.h"
#include "tracker/eval/eval_merge.h"
#include "tracker/eval/eval_progress.h"
#include "tracker/eval/eval_report.h"
#include "tracker/eval/eval_shards.h"
#include "tracker/eval/eval_sweep.h"
#include "tracker/eval/job_pool.h"
#include "tracker/eval/run_fingerprint.h"
#include "tracker/eval/output_names.h"
#include "tracker/eval/sequence_jobs.h"
#include "tracker/io/atomic_file.h"
#include "tracker/io/output_paths.h"
#include "tracker/io/text_file.h"

namespace exot {
namespace {

const char* kEvalUsage =
    "usage: exot eval --weights W.exot --dataset trek150|rmot --root DIR --out DIR [--sequences LIST]\n"
    "                 [--jobs N] [--json FILE] [--upstream-compatible] [--threads N] [--config OPTIONS.txt]\n"
    "                 [--epsilon E] [--exit-window W] [--exit-threshold PHI] [--exit-hold 0|1] [--no-odin]\n"
    "                 [--no-plots] [--resume] [--precision fp32|bf16|fp32-fast|bf16-fast|int8]\n"
    "                 [--shard K/N] [--sweep KEY=V1,V2,...]... [--exit-frames-on N] [--exit-frames-off N]\n"
    "       exot eval --merge OUT --dataset trek150|rmot --root DIR [--weights W.exot and settings]\n"
    "                 [--sequences LIST] [--json FILE] [--upstream-compatible] [--no-plots] [--sweep ...]\n"
    "                 [SHARD_OUT ...]\n"
    "\n"
    "Tracks every sequence from its first visible ground-truth box and writes, per sequence,\n"
    "OUT/<seq>.txt (x,y,w,h per frame), OUT/<seq>_scores.txt (a fingerprint of the weights and settings,\n"
    "then conf,score,score_perturbed,score_avg,exit per frame), OUT/times/<seq>_time.txt and\n"
    "OUT/plots/<seq>_exit.png, <seq>_success.png; then OUT/summary.txt and the report on stdout: AUC, OP50,\n"
    "OP75, precision@20px, P_norm, the TREK-150 toolkit's SS/NPS/GSR, and the exit metrics (AUROC, FPR at\n"
    "95% TPR, TPR/FPR of the exit decision) for EXOT's ODIN score and the STARK baseline (confidence > 0.5),\n"
    "in the shape of the paper's Table II.\n"
    "--dataset rmot: a root with auto/ and human/ folders is evaluated as both splits (OUT/auto, OUT/human).\n"
    "--sequences a,b,... or @FILE (one name per line): only those sequences.\n"
    "--jobs N: N child processes, each with --threads / N threads.\n"
    "--exit-frames-on/--exit-frames-off N: hysteresis of the exit flag (frames below / at or above phi\n"
    "before it goes up / down; default 1, 1).\n"
    "--json FILE: the summary, overall and per sequence (fractions in 0..1).\n"
    "--resume: keep the sequences that already have complete results in OUT made with the same weights file\n"
    "(its bytes) and settings; track the others, and those made otherwise again (said on stderr).\n"
    "--shard K/N: track only the K-th of N parts of the sequences (K = 0..N-1, as SLURM_ARRAY_TASK_ID for\n"
    "--array=0-(N-1); balanced by frame count, the same parts on every machine); no summary is written.\n"
    "--merge OUT: no tracking; the report from the per-sequence files in OUT and in each SHARD_OUT folder\n"
    "(copied into OUT), refused for a missing sequence, or results made with different weights or settings.\n"
    "--sweep KEY=V1,V2,...: one evaluation per combination (keys epsilon, exit_threshold, exit_window,\n"
    "exit_hold), each in OUT/KEY=V,...; OUT/sweep.txt holds the table across them.\n"
    "--upstream-compatible: upstream EXOT's analysis reproduced, quirks included (see README, Evaluation).\n"
    "--weights W.exot: the model. --root DIR: the benchmark's folder. --out DIR: where the results go.\n"
    "--threads N: threads of the network (default: the hardware threads). --no-plots: no PNG plots.\n"
    "--config FILE: odin_epsilon, exit_threshold, exit_window as 'exot calibrate --out' writes them;\n"
    "--epsilon E, --exit-window W, --exit-threshold PHI, --exit-hold 0|1 override it and the weights\n"
    "file's defaults; --no-odin: no ODIN perturbation (the exit decision uses the plain score).\n"
    "--precision P: the network's number format (as exot track; default fp32), recorded with the results,\n"
    "so --resume and --merge never mix results of two precisions.\n"
    "--child, --progress-file FILE, --weights-fingerprint FP: internal, how --jobs starts its child processes.";

std::string exact(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

struct EvalContext {
    const CliArgs* args;
    Benchmark bench;
    std::string weights_path, weights_fp;
    std::shared_ptr<const ExotWeights> weights;   // loaded in `precision` (fp32 for --merge, which runs nothing)
    Precision precision = Precision::FP32;
    int jobs = 1, threads = 1;
    bool upstream = false, plots = true;
    std::optional<ShardSpec> shard;
};

// Tracks what `work` still needs (all of it, or with --resume what has no result made with
// these weights and settings), in this process or in --jobs children.
void track(const EvalContext& c, const TrackerOptions& opt, std::vector<SequenceJob> work, const std::string& out) {
    const CliArgs& a = *c.args;
    const RunFingerprint wanted = run_fingerprint(c.weights_fp, c.weights->cfg, opt, c.precision);
    std::vector<std::string> stale;
    const size_t reused = a.flag("resume") ? drop_completed_sequences(work, wanted, stale) : 0;
    for (const std::string& s : stale)
        std::fprintf(stderr, "exot eval: --resume: %s (recorded -> now): other weights or settings, tracking it again\n",
                     s.c_str());
    if (reused)
        std::fprintf(stderr, "exot eval: --resume: %zu sequences already have results in %s\n", reused, out.c_str());
    const size_t n_todo = job_sequences(work).size();
    const size_t n_jobs = std::min<size_t>(static_cast<size_t>(c.jobs), std::max<size_t>(1, n_todo));
    const auto t0 = std::chrono::steady_clock::now();
    if (n_jobs <= 1) {
        set_num_threads(c.threads);
        if (n_todo) run_jobs_in_process(c.weights, c.weights_fp, opt, work, "", true);
    } else {
        // The children get the settings resolved here, so they record the same fingerprint.
        const ResolvedSettings r = wanted.settings;
        std::vector<std::string> base = {"eval", "--weights", c.weights_path, "--dataset", benchmark_name(c.bench),
                                         "--weights-fingerprint", c.weights_fp, "--epsilon", exact(r.epsilon),
                                         "--exit-window", std::to_string(r.exit_window), "--exit-threshold",
                                         exact(r.exit_threshold), "--exit-hold", r.exit_hold ? "1" : "0",
                                         "--exit-frames-on", std::to_string(r.exit_frames_on),
                                         "--exit-frames-off", std::to_string(r.exit_frames_off),
                                         "--precision", precision_name(c.precision)};
        // The options file may set hold_threshold, which has no flag; the flags above override the rest.
        if (a.has("config")) base.push_back("--config"), base.push_back(a.str("config"));
        if (!r.odin) base.push_back("--no-odin");
        run_jobs_in_children(base, work, n_jobs, c.threads, out);
    }
    std::printf("%stracked %zu sequences in %s (%zu job%s)%s -> %s\n",
                c.shard ? ("shard " + std::to_string(c.shard->index) + "/" + std::to_string(c.shard->count) + ": ")
                              .c_str()
                        : "",
                n_todo, clock_text(seconds_since(t0)).c_str(), n_jobs, n_jobs == 1 ? "" : "s",
                reused ? (", " + std::to_string(reused) + " reused (--resume)").c_str() : "", out.c_str());
}

}  // namespace

int cmd_eval(int argc, char** argv) {
    CliArgs a(argc, argv,
              {"weights", "dataset", "root", "out", "sequences", "jobs", "json", "threads", "config", "epsilon",
               "exit-window", "exit-threshold", "exit-hold", "progress-file", "shard", "merge", "sweep",
               "weights-fingerprint", "exit-frames-on", "exit-frames-off", "precision"},
              {"upstream-compatible", "no-plots", "no-odin", "resume", "child", "help"});
    if (a.flag("help")) {
        std::puts(kEvalUsage);
        return 0;
    }
    const bool merge = a.has("merge"), child = a.flag("child");
    if (!merge && !a.positional().empty()) throw UsageError("unexpected argument '" + a.positional()[0] + "'");
    if (merge) {
        if (a.has("out")) throw UsageError("--merge OUT names the output folder; leave out --out");
        for (const char* k : {"shard", "jobs"})
            if (a.has(k)) throw UsageError(std::string("--merge does no tracking: leave out --") + k);
        if (a.flag("resume")) throw UsageError("--merge does no tracking: leave out --resume");
        if (!a.has("weights"))
            for (const char* k : {"config", "epsilon", "exit-window", "exit-threshold", "exit-hold", "precision"})
                if (a.has(k))
                    throw UsageError(std::string("--merge: --") + k +
                                     " is checked against the results only together with --weights");
    }
    EvalContext c;
    c.args = &a;
    c.weights_path = merge ? a.str("weights") : a.required("weights");
    const std::string dataset = a.required("dataset"), root = a.required("root"),
                      out = merge ? a.str("merge") : a.required("out");
    if (out.empty()) throw UsageError("--merge needs the output folder OUT");
    try {
        c.bench = parse_benchmark(dataset);
    } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--dataset: ") + e.what());
    }
    c.jobs = a.integer("jobs", 1, 1, 256);
    c.threads = a.integer("threads", default_threads(), 1, 256);
    c.upstream = a.flag("upstream-compatible");
    c.plots = !a.flag("no-plots");
    const TrackerOptions opt = tracker_options(a);
    c.precision = precision_option(a);
    std::vector<SweepSetting> sweep;
    try {
        if (a.has("shard")) c.shard = parse_shard(a.str("shard"));
        sweep = parse_sweep(a.all("sweep"));
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
    const bool sweeping = !sweep.front().label.empty();
    if (child && (sweeping || c.shard)) throw UsageError("--child takes neither --sweep nor --shard");

    std::vector<DatasetSplit> splits = read_benchmark(c.bench, root);
    std::vector<std::string> wanted;
    try {
        if (a.has("sequences")) wanted = parse_sequence_selection(a.str("sequences"));
        const std::vector<SequenceJob> work = select_sequence_jobs(splits, out, wanted, root);  // every name must be there
        // Before anything is tracked: no two outputs may be one file, whatever the sequences are called.
        if (!child) check_output_names(eval_output_files(work, out, a.str("json")));
        refuse_outputs_over_inputs({{"--json", a.str("json")}, {"--out", out}, {"--progress-file", a.str("progress-file")}},
                                   {{"--weights", c.weights_path}, {"--root", root}, {"--config", a.str("config")}});
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
    if (a.has("json")) require_regular_or_absent(a.str("json"));
    if (a.has("progress-file")) require_regular_or_absent(a.str("progress-file"));
    if (!merge) {
        std::error_code ec;
        std::filesystem::create_directories(out, ec);
        if (ec) throw std::runtime_error(out + ": cannot create the output folder (" + ec.message() + ")");
    } else if (!std::filesystem::is_directory(out)) {
        throw std::runtime_error("--merge: " + out + ": folder not found");
    }
    if (!c.weights_path.empty()) {
        c.weights_fp = child && a.has("weights-fingerprint") ? a.str("weights-fingerprint")
                                                              : weights_fingerprint(c.weights_path);
        c.weights = ExotWeights::load(c.weights_path, merge ? Precision::FP32 : c.precision);
    }

    if (child) {
        set_num_threads(c.threads);
        run_jobs_in_process(c.weights, c.weights_fp, opt, select_sequence_jobs(splits, out, wanted, root),
                            a.str("progress-file"), false);
        return 0;
    }

    std::vector<EvalSummary> results;
    std::string json;
    for (const SweepSetting& setting : sweep) {
        const std::string out_s = sweeping ? out + "/" + setting.label : out;
        const TrackerOptions opt_s = apply_sweep_setting(opt, setting);
        std::vector<SequenceJob> work = select_sequence_jobs(splits, out_s, wanted, root);
        if (sweeping) std::printf("%s== %s -> %s\n", results.empty() ? "" : "\n", setting.label.c_str(), out_s.c_str());
        if (merge) {
            std::optional<RunFingerprint> given;
            if (c.weights) given = run_fingerprint(c.weights_fp, c.weights->cfg, opt_s, c.precision);
            std::vector<std::string> extra;
            for (const std::string& f : a.positional()) extra.push_back(sweeping ? f + "/" + setting.label : f);
            const RunFingerprint fp = gather_shard_results(work, out_s, extra, given ? &*given : nullptr);
            std::printf("merged %zu sequences made with %s\n", job_sequences(work).size(),
                        fingerprint_words(fp).c_str());
        } else {
            if (sweeping) std::filesystem::create_directories(out_s);
            if (c.shard) keep_shard(work, *c.shard);
            track(c, opt_s, work, out_s);
            if (c.shard) continue;  // the report comes from --merge once every shard is done
        }
        const EvalReport report = write_eval_report(select_sequence_jobs(splits, out_s, wanted, root), out_s,
                                                    c.upstream, c.plots);
        std::fputs(report.text.c_str(), stdout);
        results.push_back(report.overall);
        const std::string j = eval_json(benchmark_name(c.bench), c.upstream, report.overall, report.splits);
        json += (sweeping ? std::string(json.empty() ? "" : ",\n") + "  " + "\"" + setting.label + "\": " : "") + j;
    }
    if (c.shard) {
        std::printf("shard %zu/%zu done; the report: exot eval --merge %s --dataset %s --root %s%s\n", c.shard->index,
                    c.shard->count, out.c_str(), benchmark_name(c.bench), root.c_str(),
                    sweeping ? " with the same --sweep" : "");
        return 0;
    }
    if (sweeping) {
        const std::string table = format_sweep_table(sweep, results, c.upstream);
        write_text_file(out + "/sweep.txt", table);
        std::printf("\n%swrote %s/sweep.txt\n", table.c_str(), out.c_str());
        json = "{\n" + json + "}\n";
    }
    if (a.has("json")) {
        write_text_file(a.str("json"), json);
        std::printf("wrote %s\n", a.str("json").c_str());
    }
    return 0;
}

}  // namespace exot
