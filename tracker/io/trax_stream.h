// The byte stream a TraX session runs over: the process's stdin/stdout, or a TCP connection
// when TRAX_SOCKET is set. As libtrax's server does, the tracker connects to the client,
// which listens: TRAX_SOCKET=PORT means 127.0.0.1:PORT (libtrax reads only a port);
// HOST:PORT is accepted too, HOST a numeric IPv4/IPv6 address ([::1] allowed) or localhost (no
// name lookup, so the static binary needs no glibc NSS at run time). The connection is retried for `connect_timeout_s` seconds,
// since the client may start listening after it has started the tracker.
#pragma once

#include <memory>
#include <string>

namespace exot {

class TraxStream {
public:
    // stdin/stdout.
    TraxStream();
    ~TraxStream();
    TraxStream(const TraxStream&) = delete;
    TraxStream& operator=(const TraxStream&) = delete;

    // Connects to `address` (PORT or HOST:PORT). Throws std::runtime_error for a malformed
    // address or when no connection was made within the timeout.
    static std::unique_ptr<TraxStream> connect(const std::string& address, double connect_timeout_s);

    // The next line without its '\n'. False at the end of the stream (a last line without a
    // newline is returned first). Throws std::runtime_error for a read error or a line longer
    // than `max_line` bytes.
    bool read_line(std::string* line, size_t max_line = size_t(1) << 28);
    // Writes all of `text`; throws std::runtime_error when the other side is gone.
    void write(const std::string& text);
    std::string describe() const { return describe_; }

private:
    int in_ = 0, out_ = 1;
    bool socket_ = false;
    std::string describe_ = "stdin/stdout";
    std::string buffer_;
    size_t pos_ = 0;
    bool eof_ = false;
};

}  // namespace exot
