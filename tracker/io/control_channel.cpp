#include "tracker/io/control_channel.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace exot {

namespace {

std::string trim(const std::string& s) {
    const size_t a = s.find_first_not_of(" \t\r\n");
    if (a == std::string::npos) return "";
    return s.substr(a, s.find_last_not_of(" \t\r\n") - a + 1);
}

constexpr size_t kMaxLine = 4096;  // a longer line is not a command

}  // namespace

ControlCommand parse_control_command(const std::string& line) {
    ControlCommand c;
    c.text = trim(line);
    if (c.text.empty() || c.text[0] == '#') return c;
    const size_t sp = c.text.find_first_of(" \t");
    const std::string verb = c.text.substr(0, sp);
    const std::string rest = sp == std::string::npos ? "" : trim(c.text.substr(sp));
    if (verb == "quit" || verb == "reset") {
        if (!rest.empty()) {
            c.error = "'" + verb + "' takes no argument";
            return c;
        }
        c.kind = verb == "quit" ? ControlCommand::Quit : ControlCommand::Reset;
        return c;
    }
    if (verb != "init") {
        c.error = "unknown command '" + verb + "' (known: init x,y,w,h, reset, quit)";
        return c;
    }
    double v[4];
    const char* p = rest.c_str();
    for (int i = 0; i < 4; ++i) {
        char* end = nullptr;
        errno = 0;
        v[i] = std::strtod(p, &end);
        if (end == p || errno == ERANGE || !std::isfinite(v[i])) {
            c.error = "init needs x,y,w,h (4 finite numbers), got '" + rest + "'";
            return c;
        }
        p = end;
        while (*p == ' ' || *p == '\t') ++p;
        if (i < 3) {
            if (*p != ',') {
                c.error = "init needs x,y,w,h (4 numbers separated by commas), got '" + rest + "'";
                return c;
            }
            ++p;
        }
    }
    if (*p != '\0') {
        c.error = "init needs exactly 4 numbers x,y,w,h, got '" + rest + "'";
        return c;
    }
    if (!(v[2] > 0) || !(v[3] > 0)) {
        c.error = "init box has zero or negative size: '" + rest + "'";
        return c;
    }
    c.kind = ControlCommand::Init;
    c.box = Box{v[0], v[1], v[2], v[3]};
    return c;
}

ControlChannel::ControlChannel(const std::string& source) : source_(source) {
    if (source == "stdin" || source == "-") {
        fd_ = STDIN_FILENO;
    } else {
        struct stat st {};
        if (::stat(source.c_str(), &st) != 0)
            throw std::runtime_error("--control " + source + ": " + std::strerror(errno) +
                                     " (give stdin or a FIFO made with mkfifo)");
        if (S_ISREG(st.st_mode)) throw std::runtime_error("--control " + source + ": a regular file, not a FIFO");
        fd_ = ::open(source.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
        if (fd_ < 0) throw std::runtime_error("--control " + source + ": cannot open: " + std::strerror(errno));
        own_fd_ = true;
    }
    reader_ = std::thread([this] { read_loop(); });
}

ControlChannel::~ControlChannel() {
    stop_ = true;
    if (reader_.joinable()) reader_.join();
    if (own_fd_) ::close(fd_);
}

std::vector<ControlCommand> ControlChannel::take() {
    std::lock_guard<std::mutex> lock(mu_);
    std::vector<ControlCommand> out;
    out.swap(pending_);
    return out;
}

void ControlChannel::read_loop() {
    std::string line;
    char buf[512];
    while (!stop_) {
        pollfd p{fd_, POLLIN, 0};
        const int r = ::poll(&p, 1, 100);  // wakes up to see stop_
        if (r < 0 && errno == EINTR) continue;
        if (r < 0) return;
        if (r == 0) continue;
        const ssize_t n = ::read(fd_, buf, sizeof buf);
        if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
        if (n <= 0) return;  // end of stdin: no more commands
        for (ssize_t i = 0; i < n; ++i) {
            if (buf[i] != '\n') {
                if (line.size() < kMaxLine) line += buf[i];
                continue;
            }
            ControlCommand c = parse_control_command(line);
            line.clear();
            if (c.kind == ControlCommand::Invalid && c.error.empty()) continue;
            std::lock_guard<std::mutex> lock(mu_);
            pending_.push_back(std::move(c));
        }
    }
}

}  // namespace exot
