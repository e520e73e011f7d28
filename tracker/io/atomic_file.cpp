#include "tracker/io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace exot {
namespace {

std::string folder_of(const std::string& path) {
    const size_t slash = path.find_last_of('/');
    if (slash == std::string::npos) return ".";
    return slash == 0 ? "/" : path.substr(0, slash);
}

// The permissions a plain open(O_CREAT, 0666) would give; mkstemp makes 0600.
mode_t default_mode() {
    static const mode_t mode = [] {
        const mode_t mask = ::umask(022);
        ::umask(mask);
        return static_cast<mode_t>(0666 & ~mask);
    }();
    return mode;
}

[[noreturn]] void fail(const std::string& path, const std::string& what, int err) {
    throw std::runtime_error(path + ": " + what + (err ? std::string(": ") + std::strerror(err) : std::string()));
}

}  // namespace

void require_regular_or_absent(const std::string& path) {
    struct stat st;
    if (::lstat(path.c_str(), &st) != 0) {
        if (errno == ENOENT) return;
        fail(path, "cannot check the output path", errno);
    }
    if (!S_ISREG(st.st_mode))
        fail(path, std::string("refusing to replace ") +
                       (S_ISLNK(st.st_mode)   ? "a symbolic link"
                        : S_ISDIR(st.st_mode) ? "a folder"
                        : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "a device"
                                                                      : "something that is not a regular file") +
                       " with an output file",
             0);
}

AtomicFile::AtomicFile(const std::string& path) : path_(path) {
    if (path.empty()) throw std::runtime_error("empty output file name");
    require_regular_or_absent(path);
    std::string tmpl = path + ".part.XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    // mkstemp opens with O_CREAT|O_EXCL: it never follows or reuses an existing name.
    fd_ = ::mkostemp(buf.data(), O_CLOEXEC);
    if (fd_ < 0) fail(path, "cannot create a temporary file in " + folder_of(path), errno);
    tmp_ = buf.data();
    if (::fchmod(fd_, default_mode()) != 0) {
        const int e = errno;
        discard();
        fail(path, "cannot set the permissions of the temporary file", e);
    }
}

AtomicFile::~AtomicFile() {
    if (!committed_) discard();
}

void AtomicFile::discard() noexcept {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    if (!tmp_.empty()) ::unlink(tmp_.c_str());
    tmp_.clear();
}

void AtomicFile::write(const void* data, size_t size) {
    if (fd_ < 0) throw std::logic_error(path_ + ": write after commit or failure");
    const char* p = static_cast<const char*>(data);
    while (size > 0) {
        const ssize_t n = ::write(fd_, p, size);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            const int e = n < 0 ? errno : ENOSPC;
            discard();
            fail(path_, "write failed", e);
        }
        p += n;
        size -= static_cast<size_t>(n);
    }
}

void AtomicFile::commit() {
    if (fd_ < 0) throw std::logic_error(path_ + ": commit after commit or failure");
    if (::fsync(fd_) != 0) {
        const int e = errno;
        discard();
        fail(path_, "write failed (fsync)", e);
    }
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) {
        const int e = errno;
        discard();
        fail(path_, "write failed (close)", e);
    }
    try {
        require_regular_or_absent(path_);  // something may have been put there meanwhile
    } catch (...) {
        discard();
        throw;
    }
    if (::rename(tmp_.c_str(), path_.c_str()) != 0) {
        const int e = errno;
        discard();
        fail(path_, "cannot rename the finished file into place", e);
    }
    committed_ = true;
    tmp_.clear();
    // The rename itself reaches the disk with the folder's metadata.
    const int dir = ::open(folder_of(path_).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dir >= 0) {
        ::fsync(dir);
        ::close(dir);
    }
}

void write_file_atomically(const std::string& path, const std::string& text) {
    AtomicFile f(path);
    f.write(text);
    f.commit();
}

}  // namespace exot
