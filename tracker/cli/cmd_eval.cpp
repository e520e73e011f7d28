// `exot eval`: run the tracker over a benchmark in its published layout, write the
// per-sequence results in the toolkits' format, then compute and report the metrics as the
// benchmarks and the EXOT paper do (tracker/eval/box_metrics.h, tracker/eval/eval_summary.h).
//
// --jobs N runs the sequences in N child processes of this same binary, each given a
// --sequences subset and the same OUT; the parent then reads every sequence's files back, so
// the summary is computed the same way (from the same files) whatever N is.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "engine/thread_pool.h"
#include "tracker/eval/benchmark_layout.h"
#include "tracker/eval/box_metrics.h"
#include "tracker/cli/commands.h"
#include "tracker/cli/args.h"
#include "tracker/cli/tracker_options.h"
#include "tracker/eval/eval_files.h"
#include "tracker/eval/eval_summary.h"
#include "tracker/viz/exit_plot.h"
#include "tracker/core/exot_tracker.h"
#include "tracker/viz/line_plot.h"
#include "tracker/io/png_writer.h"
#include "tracker/eval/sequence_runner.h"

namespace exot {
namespace fs = std::filesystem;
namespace {

const char* kEvalUsage =
    "usage: exot eval --weights W.exot --dataset trek150|rmot --root DIR --out DIR [--sequences LIST]\n"
    "                 [--jobs N] [--json FILE] [--upstream-compatible] [--threads N] [--config OPTIONS.txt]\n"
    "                 [--epsilon E] [--exit-window W] [--exit-threshold PHI] [--exit-hold 0|1] [--no-odin]\n"
    "                 [--no-plots] [--resume]\n"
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

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string clock_text(double s) {
    if (!std::isfinite(s) || s < 0) return "--:--";
    const long t = std::lround(s);
    char buf[32];
    if (t >= 3600)
        std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
    else
        std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
    return buf;
}

// The progress line on stderr: rewritten in place on a terminal, one line per finished
// sequence (or every 10 s) otherwise.
class Progress {
public:
    Progress(size_t total_frames, size_t sequences) : total_(total_frames), sequences_(sequences) {
        tty_ = isatty(STDERR_FILENO) != 0;
    }
    // `what` describes the current position; `force` prints even when printed recently.
    void update(size_t frames_done, const std::string& what, bool force) {
        const double el = seconds_since(start_);
        const double since = seconds_since(last_);
        if (!force && since < (tty_ ? 0.25 : 10.0)) return;
        last_ = Clock::now();
        const double fps = el > 0 ? static_cast<double>(frames_done) / el : 0;
        const double eta = fps > 0 ? static_cast<double>(total_ - std::min(total_, frames_done)) / fps : NAN;
        char buf[512];
        std::snprintf(buf, sizeof buf, "[eval] %s, frames %zu/%zu, %.1f fps, elapsed %s, ETA %s", what.c_str(),
                      frames_done, total_, fps, clock_text(el).c_str(), clock_text(eta).c_str());
        if (tty_)
            std::fprintf(stderr, "\r%-120s", buf);
        else
            std::fprintf(stderr, "%s\n", buf);
        std::fflush(stderr);
        dirty_ = tty_;
    }
    void finish() {
        if (dirty_) std::fputc('\n', stderr);
        dirty_ = false;
    }
    size_t sequences() const { return sequences_; }
    bool tty() const { return tty_; }

private:
    size_t total_, sequences_;
    bool tty_ = false, dirty_ = false;
    Clock::time_point start_ = Clock::now(), last_ = Clock::time_point{};
};

// A child's frame and finished-sequence counts for the parent, replaced atomically.
struct Done {
    size_t frames = 0, sequences = 0;
};

void write_progress_file(const std::string& path, Done d) {
    if (path.empty()) return;
    {
        std::ofstream f(path + ".part", std::ios::trunc);
        f << d.frames << " " << d.sequences << "\n";
    }
    std::error_code ec;
    fs::rename(path + ".part", path, ec);
}

Done read_progress_file(const std::string& path) {
    std::ifstream f(path);
    Done d;
    if (!(f >> d.frames >> d.sequences)) return Done{};
    return d;
}

// Frames each sequence will take (its whole length: every frame is at least read or skipped).
size_t total_frames(const std::vector<const Sequence*>& seqs) {
    size_t n = 0;
    for (const Sequence* s : seqs) n += s->size();
    return n;
}

struct Job {
    const DatasetSplit* split = nullptr;
    std::string out;  // the split's output folder
    std::vector<const Sequence*> sequences;
};

// Runs every sequence of `jobs` in this process.
void run_in_process(const std::shared_ptr<const ExotWeights>& weights, const TrackerOptions& opt,
                    const std::vector<Job>& jobs, const std::string& progress_file, bool show_progress) {
    std::vector<const Sequence*> all;
    for (const Job& j : jobs) all.insert(all.end(), j.sequences.begin(), j.sequences.end());
    Progress progress(total_frames(all), all.size());
    ExotTracker tracker(weights, opt);
    if (show_progress && !tracker.exit_aware())
        std::fprintf(stderr, "exot eval: note: the weights have no OOD head; EXOT's exit metrics are not meaningful\n");
    size_t done = 0, k = 0;
    auto last_file = Clock::now();
    for (const Job& j : jobs)
        for (const Sequence* s : j.sequences) {
            ++k;
            const std::string what = "sequence " + std::to_string(k) + "/" + std::to_string(all.size()) + " " + s->name;
            const SequenceRun r = run_sequence(tracker, *s, [&](size_t i) {
                ++done;
                if (show_progress)
                    progress.update(done, what + " frame " + std::to_string(i + 1) + "/" + std::to_string(s->size()),
                                    false);
                if (!progress_file.empty() && seconds_since(last_file) > 0.5) {
                    write_progress_file(progress_file, Done{done, k - 1});
                    last_file = Clock::now();
                }
            });
            write_sequence_run(j.out, s->name, r);
            write_progress_file(progress_file, Done{done, k});
            if (show_progress && !progress.tty()) progress.update(done, what + " done", true);
        }
    if (show_progress) {
        if (progress.tty()) progress.update(done, "all " + std::to_string(all.size()) + " sequences done", true);
        progress.finish();
    }
}

std::string self_exe() {
    char buf[4096];
    const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
    if (n <= 0) throw std::runtime_error("cannot find this program's own path (/proc/self/exe)");
    buf[n] = '\0';
    return buf;
}

// Splits the sequences of one split over `n` workers, longest first onto the least loaded.
std::vector<std::vector<const Sequence*>> balance(const std::vector<const Sequence*>& seqs, size_t n) {
    std::vector<const Sequence*> order = seqs;
    std::stable_sort(order.begin(), order.end(),
                     [](const Sequence* a, const Sequence* b) { return a->size() > b->size(); });
    std::vector<std::vector<const Sequence*>> parts(n);
    std::vector<size_t> load(n, 0);
    for (const Sequence* s : order) {
        const size_t k = static_cast<size_t>(std::min_element(load.begin(), load.end()) - load.begin());
        parts[k].push_back(s);
        load[k] += s->size();
    }
    return parts;
}

struct Child {
    pid_t pid = -1;
    std::string progress_file, description;
};

void stop_children(std::vector<Child>& children) {
    for (Child& c : children)
        if (c.pid > 0) kill(c.pid, SIGTERM);
    for (Child& c : children)
        if (c.pid > 0) {
            int st = 0;
            waitpid(c.pid, &st, 0);
            c.pid = -1;
        }
}

// Runs one split's sequences in `n` child processes and waits for them.
void run_in_children(const std::vector<std::string>& base_args, const Job& job, size_t n, int threads_each,
                     const std::string& progress_dir, Progress& progress, Done& before) {
    const std::string exe = self_exe();
    std::vector<Child> children;
    const auto parts = balance(job.sequences, n);
    for (size_t k = 0; k < parts.size(); ++k) {
        if (parts[k].empty()) continue;
        std::string names;
        for (const Sequence* s : parts[k]) names += (names.empty() ? "" : ",") + s->name;
        Child c;
        c.progress_file = progress_dir + "/job" + std::to_string(k);
        c.description = "job " + std::to_string(k + 1) + " (" + std::to_string(parts[k].size()) + " sequences)";
        std::vector<std::string> args = base_args;
        for (const std::string& s :
             {std::string("--root"), job.split->root, std::string("--out"), job.out, std::string("--sequences"), names,
              std::string("--threads"), std::to_string(threads_each), std::string("--progress-file"), c.progress_file,
              std::string("--child")})
            args.push_back(s);
        std::vector<char*> argv;
        argv.push_back(const_cast<char*>(exe.c_str()));
        for (std::string& s : args) argv.push_back(s.data());
        argv.push_back(nullptr);
        std::fflush(stdout);
        std::fflush(stderr);
        const pid_t pid = fork();
        if (pid < 0) {
            stop_children(children);
            throw std::runtime_error("cannot start a child process (fork failed)");
        }
        if (pid == 0) {
            execv(exe.c_str(), argv.data());
            std::fprintf(stderr, "exot eval: cannot run %s\n", exe.c_str());
            _exit(127);
        }
        c.pid = pid;
        children.push_back(c);
    }
    size_t running = children.size();
    const std::string where = job.split->name.empty() ? "" : job.split->name + ": ";
    while (running > 0) {
        for (Child& c : children) {
            if (c.pid <= 0) continue;
            int st = 0;
            const pid_t r = waitpid(c.pid, &st, WNOHANG);
            if (r == 0) continue;
            c.pid = -1;
            --running;
            if (r < 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) {
                progress.finish();
                stop_children(children);
                const std::string why = r < 0             ? "could not be waited for"
                                        : WIFSIGNALED(st) ? "was killed by signal " + std::to_string(WTERMSIG(st))
                                                          : "failed with exit code " + std::to_string(WEXITSTATUS(st));
                throw std::runtime_error(where + c.description + " " + why + " (its messages are above)");
            }
        }
        Done done = before;
        for (const Child& c : children) {
            const Done d = read_progress_file(c.progress_file);
            done.frames += d.frames;
            done.sequences += d.sequences;
        }
        progress.update(done.frames,
                        where + std::to_string(children.size()) + " jobs, sequences " + std::to_string(done.sequences) +
                            "/" + std::to_string(progress.sequences()) + " done",
                        running == 0);
        if (running > 0) std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    for (const Child& c : children) {
        const Done d = read_progress_file(c.progress_file);
        before.frames += d.frames;
        before.sequences += d.sequences;
        std::error_code ec;
        fs::remove(c.progress_file, ec);
    }
}

std::vector<std::string> sequence_filter(const std::string& spec) {
    std::vector<std::string> names;
    if (!spec.empty() && spec[0] == '@') {
        std::ifstream f(spec.substr(1));
        if (!f) throw UsageError("--sequences: cannot open the list file '" + spec.substr(1) + "'");
        for (std::string l; std::getline(f, l);) {
            while (!l.empty() && (l.back() == '\r' || l.back() == ' ' || l.back() == '\t')) l.pop_back();
            if (!l.empty() && l[0] != '#') names.push_back(l);
        }
    } else {
        std::stringstream ss(spec);
        for (std::string n; std::getline(ss, n, ',');)
            if (!n.empty()) names.push_back(n);
    }
    if (names.empty()) throw UsageError("--sequences names no sequence");
    return names;
}

// Plot file names keep the sequence's sub-folder ("P01/P01-..." -> plots/P01/P01-..._exit.png).
void write_plots(const std::string& out, const Sequence& seq, const SequenceRun& run, const SequenceEval& e) {
    const std::string base = out + "/plots/" + seq.name;
    std::error_code ec;
    fs::create_directories(fs::path(base).parent_path(), ec);
    if (run.init_frame < seq.size()) {
        ExitPlotData d;
        d.threshold = run.exit_threshold;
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
        LinePlot p;
        p.title = "SUCCESS PLOT " + seq.name;
        p.x_label = "OVERLAP THRESHOLD";
        p.y_label = "SUCCESS RATE";
        char label[64];
        std::snprintf(label, sizeof label, "EXOT AUC %.1f", 100 * e.box.auc);
        p.series.push_back(PlotSeries{overlap_thresholds(), e.box.success, Rgb{200, 40, 40}, label});
        write_png(base + "_success.png", render_line_plot(p));
    }
}

void write_overall_success_plot(const std::string& out, const EvalSummary& s) {
    if (s.box.visible == 0) return;
    LinePlot p;
    p.title = "SUCCESS PLOT" + (s.name.empty() ? std::string() : " " + s.name);
    p.x_label = "OVERLAP THRESHOLD";
    p.y_label = "SUCCESS RATE";
    char label[64];
    std::snprintf(label, sizeof label, "EXOT AUC %.1f (%zu SEQUENCES)", 100 * s.box.auc, s.sequences.size());
    p.series.push_back(PlotSeries{overlap_thresholds(), s.box.success, Rgb{200, 40, 40}, label});
    std::error_code ec;
    fs::create_directories(out + "/plots", ec);
    write_png(out + "/plots/success.png", render_line_plot(p));
}

void write_text(const std::string& path, const std::string& text) {
    std::ofstream f(path, std::ios::trunc);
    f << text;
    if (!f) throw std::runtime_error(path + ": cannot write");
}

}  // namespace

int cmd_eval(int argc, char** argv) {
    CliArgs a(argc, argv,
              {"weights", "dataset", "root", "out", "sequences", "jobs", "json", "threads", "config", "epsilon",
               "exit-window", "exit-threshold", "exit-hold", "progress-file"},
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
    const bool upstream = a.flag("upstream-compatible"), child = a.flag("child");
    const BoxMetricsMode mode = upstream ? BoxMetricsMode::Upstream : BoxMetricsMode::Standard;

    std::vector<DatasetSplit> splits = read_benchmark(bench, root);
    // The selection, per split, in dataset order.
    std::vector<Job> work;
    {
        std::set<std::string> wanted, found;
        if (a.has("sequences"))
            for (const std::string& n : sequence_filter(a.str("sequences"))) wanted.insert(n);
        for (const DatasetSplit& s : splits) {
            Job j;
            j.split = &s;
            j.out = s.name.empty() ? out : out + "/" + s.name;
            for (const Sequence& q : s.sequences)
                if (wanted.empty() || wanted.count(q.name)) {
                    j.sequences.push_back(&q);
                    found.insert(q.name);
                }
            work.push_back(j);
        }
        for (const std::string& n : wanted)
            if (!found.count(n)) throw UsageError("--sequences: no sequence named '" + n + "' under " + root);
    }
    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec) throw std::runtime_error(out + ": cannot create the output folder (" + ec.message() + ")");

    if (child) {
        set_num_threads(threads);
        run_in_process(ExotWeights::load(weights_path), opt, work, a.str("progress-file"), false);
        return 0;
    }

    // What still has to run: everything, or with --resume the sequences without complete results.
    std::vector<Job> todo = work;
    size_t reused = 0;
    if (a.flag("resume"))
        for (Job& j : todo) {
            std::vector<const Sequence*> left;
            for (const Sequence* s : j.sequences) {
                bool complete = false;
                try {
                    complete = fs::exists(run_scores_path(j.out, s->name)) &&
                               read_sequence_run(j.out, s->name, s->size()).size();
                } catch (const std::exception&) {
                    complete = false;  // unreadable or partial: run it again
                }
                if (complete)
                    ++reused;
                else
                    left.push_back(s);
            }
            j.sequences = left;
        }
    if (reused)
        std::fprintf(stderr, "exot eval: --resume: %zu sequences already have results in %s\n", reused, out.c_str());
    std::vector<const Sequence*> all;
    for (const Job& j : todo) all.insert(all.end(), j.sequences.begin(), j.sequences.end());
    const size_t n_jobs = std::min<size_t>(static_cast<size_t>(jobs), std::max<size_t>(1, all.size()));
    const auto t0 = Clock::now();
    if (n_jobs <= 1) {
        set_num_threads(threads);
        if (!all.empty()) run_in_process(ExotWeights::load(weights_path), opt, todo, "", true);
    } else {
        std::vector<std::string> base = {"eval", "--weights", weights_path, "--dataset", benchmark_name(bench)};
        for (const char* k : {"config", "epsilon", "exit-window", "exit-threshold", "exit-hold"})
            if (a.has(k)) base.push_back(std::string("--") + k), base.push_back(a.str(k));
        if (a.flag("no-odin")) base.push_back("--no-odin");
        const std::string progress_dir = out + "/.progress";
        fs::create_directories(progress_dir, ec);
        Progress progress(total_frames(all), all.size());
        Done done;
        const int each = std::max(1, threads / static_cast<int>(n_jobs));
        for (const Job& j : todo)
            if (!j.sequences.empty())
                run_in_children(base, j, std::min(n_jobs, j.sequences.size()), each, progress_dir, progress, done);
        progress.finish();
        fs::remove_all(progress_dir, ec);
    }
    const double wall = seconds_since(t0);

    // The summary, from the files on disk in both cases.
    std::vector<EvalSummary> summaries;
    std::vector<SequenceEval> everything;
    std::string report;
    for (const Job& j : work) {
        std::vector<SequenceEval> evals;
        for (const Sequence* s : j.sequences) {
            const SequenceRun run = read_sequence_run(j.out, s->name, s->size());
            evals.push_back(evaluate_sequence(*s, run, mode));
            if (!a.flag("no-plots")) write_plots(j.out, *s, run, evals.back());
        }
        for (SequenceEval e : evals) {
            if (work.size() > 1) e.name = j.split->name + "/" + e.name;  // unique across splits
            everything.push_back(std::move(e));
        }
        summaries.push_back(summarize(j.split->name, std::move(evals)));
        const EvalSummary& s = summaries.back();
        const std::string text = format_sequence_table(s) + "\n" + format_summary(s, upstream);
        write_text(j.out + "/summary.txt", text);
        if (!a.flag("no-plots")) write_overall_success_plot(j.out, s);
        report += (report.empty() ? "" : "\n") + text;
    }
    const EvalSummary overall = summaries.size() == 1 ? summaries[0] : summarize("", everything);
    if (summaries.size() > 1) {
        const std::string text = "all splits together:\n" + format_summary(overall, upstream);
        write_text(out + "/summary.txt", text);
        report += "\n" + text;
    }
    std::fputs(report.c_str(), stdout);
    std::printf("tracked %zu sequences in %s (%zu job%s)%s -> %s\n", all.size(), clock_text(wall).c_str(), n_jobs,
                n_jobs == 1 ? "" : "s", reused ? (", " + std::to_string(reused) + " reused (--resume)").c_str() : "",
                out.c_str());
    if (a.has("json")) {
        write_text(a.str("json"), eval_json(benchmark_name(bench), upstream, overall, summaries));
        std::printf("wrote %s\n", a.str("json").c_str());
    }
    return 0;
}

}  // namespace exot
