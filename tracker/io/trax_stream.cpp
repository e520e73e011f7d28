#include "tracker/io/trax_stream.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace exot {

TraxStream::TraxStream() = default;

TraxStream::~TraxStream() {
    if (socket_) {
        ::shutdown(in_, SHUT_RDWR);
        ::close(in_);
    }
}

std::unique_ptr<TraxStream> TraxStream::connect(const std::string& address, double timeout_s) {
    std::string host = "127.0.0.1", port = address;
    const size_t colon = address.rfind(':');
    if (colon != std::string::npos) {
        host = address.substr(0, colon);
        port = address.substr(colon + 1);
    }
    char* end = nullptr;
    const long p = std::strtol(port.c_str(), &end, 10);
    if (port.empty() || *end != '\0' || p < 1 || p > 65535 || host.empty())
        throw std::runtime_error("TRAX_SOCKET='" + address + "' is not PORT or HOST:PORT (port 1..65535)");
    // Numeric addresses only (and localhost): no name lookup, which a static binary cannot do
    // without the build machine's glibc.
    sockaddr_storage addr{};
    socklen_t addr_len = 0;
    const std::string ip = host == "localhost" ? "127.0.0.1" : host;
    auto* v4 = reinterpret_cast<sockaddr_in*>(&addr);
    auto* v6 = reinterpret_cast<sockaddr_in6*>(&addr);
    std::string bare = ip;
    if (bare.size() > 2 && bare.front() == '[' && bare.back() == ']') bare = bare.substr(1, bare.size() - 2);
    if (::inet_pton(AF_INET, bare.c_str(), &v4->sin_addr) == 1) {
        v4->sin_family = AF_INET;
        v4->sin_port = htons(static_cast<uint16_t>(p));
        addr_len = sizeof(sockaddr_in);
    } else if (::inet_pton(AF_INET6, bare.c_str(), &v6->sin6_addr) == 1) {
        v6->sin6_family = AF_INET6;
        v6->sin6_port = htons(static_cast<uint16_t>(p));
        addr_len = sizeof(sockaddr_in6);
    } else {
        throw std::runtime_error("TRAX_SOCKET: host '" + host + "' is not a numeric IPv4/IPv6 address or localhost");
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    std::string last_error;
    int fd = -1;
    while (true) {
        const int s = ::socket(addr.ss_family, SOCK_STREAM, 0);
        if (s < 0) throw std::runtime_error(std::string("TRAX_SOCKET: cannot create a socket: ") + std::strerror(errno));
        if (::connect(s, reinterpret_cast<const sockaddr*>(&addr), addr_len) == 0) {
            fd = s;
            break;
        }
        last_error = std::strerror(errno);
        ::close(s);
        if (std::chrono::steady_clock::now() >= deadline) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (fd < 0)
        throw std::runtime_error("TRAX_SOCKET: no TraX client listening at " + host + ":" + port + " within " +
                                 std::to_string(static_cast<int>(timeout_s)) + " s (" + last_error + ")");
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);  // one small message per frame
    auto st = std::unique_ptr<TraxStream>(new TraxStream());
    st->in_ = st->out_ = fd;
    st->socket_ = true;
    st->describe_ = "TCP " + host + ":" + port;
    return st;
}

bool TraxStream::read_line(std::string* line, size_t max_line) {
    line->clear();
    while (true) {
        const size_t nl = buffer_.find('\n', pos_);
        if (nl != std::string::npos) {
            if (nl - pos_ > max_line) throw std::runtime_error("a message longer than " + std::to_string(max_line) + " bytes");
            line->assign(buffer_, pos_, nl - pos_);
            pos_ = nl + 1;
            return true;
        }
        if (buffer_.size() - pos_ > max_line)
            throw std::runtime_error("a message longer than " + std::to_string(max_line) + " bytes");
        if (eof_) {
            if (pos_ >= buffer_.size()) return false;
            line->assign(buffer_, pos_, std::string::npos);
            pos_ = buffer_.size();
            return true;
        }
        buffer_.erase(0, pos_);
        pos_ = 0;
        char chunk[65536];
        const ssize_t n = socket_ ? ::recv(in_, chunk, sizeof chunk, 0) : ::read(in_, chunk, sizeof chunk);
        if (n < 0) {
            if (errno == EINTR) continue;
            throw std::runtime_error(describe_ + ": read failed: " + std::strerror(errno));
        }
        if (n == 0) eof_ = true;
        buffer_.append(chunk, static_cast<size_t>(n));
    }
}

void TraxStream::write(const std::string& text) {
    size_t done = 0;
    while (done < text.size()) {
        const ssize_t n = socket_ ? ::send(out_, text.data() + done, text.size() - done, MSG_NOSIGNAL)
                                  : ::write(out_, text.data() + done, text.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            throw std::runtime_error(describe_ + ": write failed: " + std::strerror(errno));
        }
        done += static_cast<size_t>(n);
    }
}

}  // namespace exot
