// Output files that are complete or absent: the bytes go to a fresh temporary beside the
// target (created with O_EXCL, so a planted symlink or file is never written through), are
// fsynced, and the temporary is renamed over the target only when everything was written.
// A crash, a full disk or a signal leaves the old file (or none) and at most a
// `NAME.part.XXXXXX` temporary, never a cut file under the real name.
#pragma once

#include <string>

namespace exot {

class AtomicFile {
public:
    // Refuses (std::runtime_error naming `path`) a target that exists and is not a regular
    // file (a device such as /dev/full, a folder, a symlink, a FIFO), before creating anything.
    explicit AtomicFile(const std::string& path);
    // Removes the temporary unless commit() succeeded.
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    // Appends bytes; a failed or short write throws std::runtime_error naming the target.
    void write(const void* data, size_t size);
    void write(const std::string& text) { write(text.data(), text.size()); }
    // fsync, close, rename over the target (re-checked to still be a regular file or absent),
    // fsync of the folder. Throws naming the target; the temporary is then removed.
    void commit();

    const std::string& path() const { return path_; }

private:
    void discard() noexcept;
    std::string path_, tmp_;
    int fd_ = -1;
    bool committed_ = false;
};

// The whole of `text` as `path`, through an AtomicFile.
void write_file_atomically(const std::string& path, const std::string& text);

// Throws std::runtime_error("PATH: ...") when `path` exists and is not a regular file (an
// output would replace a device, folder, symlink or FIFO).
void require_regular_or_absent(const std::string& path);

}  // namespace exot
