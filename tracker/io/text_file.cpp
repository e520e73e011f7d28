#include "tracker/io/text_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "tracker/io/atomic_file.h"

namespace exot {

std::string read_text_file(const std::string& path, const std::string& what, size_t max_bytes) {
    auto fail = [&](const std::string& why) { throw std::runtime_error(path + ": " + why); };
    // O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused below as not regular.
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) fail("cannot open " + what + ": " + std::strerror(errno));
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    struct stat st;
    if (::fstat(fd, &st) != 0) fail("cannot stat " + what + ": " + std::strerror(errno));
    if (!S_ISREG(st.st_mode)) fail(what + " is not a regular file");
    const std::string limit = max_bytes >= (size_t(1) << 20) && max_bytes % (size_t(1) << 20) == 0
                                  ? std::to_string(max_bytes >> 20) + " MiB"
                                  : std::to_string(max_bytes) + " bytes";
    if (static_cast<unsigned long long>(st.st_size) > max_bytes)
        fail(what + " is larger than " + limit + " (" + std::to_string(st.st_size) + " bytes)");
    // The size may change while reading: the limit holds for what is read, not for what stat said.
    std::string text(static_cast<size_t>(st.st_size) + 1, '\0');
    size_t got = 0;
    for (;;) {
        if (got == text.size()) {
            if (text.size() > max_bytes) fail(what + " is larger than " + limit);
            text.resize(std::min(max_bytes + 1, text.size() * 2));
        }
        const ssize_t n = ::read(fd, &text[got], text.size() - got);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) fail("cannot read " + what + ": " + std::strerror(errno));
        if (n == 0) break;
        got += static_cast<size_t>(n);
    }
    if (got > max_bytes) fail(what + " is larger than " + limit);
    text.resize(got);
    return text;
}

void write_text_file(const std::string& path, const std::string& text) { write_file_atomically(path, text); }

}  // namespace exot
