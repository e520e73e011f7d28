#include "tracker/eval/eval_progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace exot {

double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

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

EvalProgress::EvalProgress(size_t total_frames, size_t sequences) : total_(total_frames), sequences_(sequences) {
    tty_ = isatty(STDERR_FILENO) != 0;
}

void EvalProgress::update(size_t frames_done, const std::string& what, bool force) {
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

void EvalProgress::finish() {
    if (dirty_) std::fputc('\n', stderr);
    dirty_ = false;
}

}  // namespace exot
