#include "tracker/eval/job_pool.h"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "tracker/eval/eval_progress.h"
#include "tracker/eval/sequence_runner.h"
#include "tracker/io/atomic_file.h"
#include "tracker/io/text_file.h"

namespace exot {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;

// A child's frame and finished-sequence counts for the parent, replaced atomically.
struct Done {
    size_t frames = 0, sequences = 0;
};

void write_progress_file(const std::string& path, Done d) {
    if (path.empty()) return;
    write_file_atomically(path, std::to_string(d.frames) + " " + std::to_string(d.sequences) + "\n");
}

// A missing or unreadable file (the child has not written it yet) counts as nothing done.
Done read_progress_file(const std::string& path) {
    Done d;
    try {
        std::istringstream f(read_text_file(path, "the progress file", 4096));
        if (!(f >> d.frames >> d.sequences)) return Done{};
    } catch (const std::runtime_error&) {
        return Done{};
    }
    return d;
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
void run_split_in_children(const std::vector<std::string>& base_args, const SequenceJob& job, size_t n,
                           int threads_each, const std::string& progress_dir, EvalProgress& progress, Done& before) {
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
        const pid_t parent = getpid();
        const pid_t pid = fork();
        if (pid < 0) {
            stop_children(children);
            throw std::runtime_error("cannot start a child process (fork failed)");
        }
        if (pid == 0) {
            // The child dies with its parent; checked after setting, as the parent may have
            // died before (the child is then already someone else's). Its unfinished files are
            // temporaries (tracker/io/atomic_file.h), never taken for results.
            if (prctl(PR_SET_PDEATHSIG, SIGTERM) != 0 || getppid() != parent) _exit(125);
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

}  // namespace

void run_jobs_in_process(const std::shared_ptr<const ExotWeights>& weights, const std::string& weights_fp,
                         const TrackerOptions& opt,
                         const std::vector<SequenceJob>& jobs, const std::string& progress_file, bool show_progress) {
    const std::vector<const Sequence*> all = job_sequences(jobs);
    EvalProgress progress(total_frames(all), all.size());
    TrackingLoop tracker(weights, opt);
    if (show_progress && !tracker.exit_aware())
        std::fprintf(stderr, "exot eval: note: the weights have no OOD head; EXOT's exit metrics are not meaningful\n");
    size_t done = 0, k = 0;
    auto last_file = Clock::now();
    for (const SequenceJob& j : jobs)
        for (const Sequence* s : j.sequences) {
            ++k;
            const std::string what = "sequence " + std::to_string(k) + "/" + std::to_string(all.size()) + " " + s->name;
            SequenceRun r = run_sequence(tracker, *s, [&](size_t i) {
                ++done;
                if (show_progress)
                    progress.update(done, what + " frame " + std::to_string(i + 1) + "/" + std::to_string(s->size()),
                                    false);
                if (!progress_file.empty() && seconds_since(last_file) > 0.5) {
                    write_progress_file(progress_file, Done{done, k - 1});
                    last_file = Clock::now();
                }
            });
            r.fingerprint.weights = weights_fp;
            r.fingerprint.precision = weights->precision;
            write_sequence_run(j.out, s->name, r);
            write_progress_file(progress_file, Done{done, k});
            if (show_progress && !progress.tty()) progress.update(done, what + " done", true);
        }
    if (show_progress) {
        if (progress.tty()) progress.update(done, "all " + std::to_string(all.size()) + " sequences done", true);
        progress.finish();
    }
}

void run_jobs_in_children(const std::vector<std::string>& child_args, const std::vector<SequenceJob>& jobs,
                          size_t workers, int threads, const std::string& out) {
    const std::vector<const Sequence*> all = job_sequences(jobs);
    const std::string progress_dir = out + "/.progress";
    std::error_code ec;
    fs::create_directories(progress_dir, ec);
    EvalProgress progress(total_frames(all), all.size());
    Done done;
    const int each = std::max(1, threads / static_cast<int>(workers));
    for (const SequenceJob& j : jobs)
        if (!j.sequences.empty())
            run_split_in_children(child_args, j, std::min(workers, j.sequences.size()), each, progress_dir, progress,
                                  done);
    progress.finish();
    fs::remove_all(progress_dir, ec);
}

}  // namespace exot
