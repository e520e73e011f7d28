// A test program's own folder for the files it writes.
#pragma once

#include <string>

namespace exot_test {

// <testdata>/<name>_<pid>: per process, so parallel runs do not meet; removed with all it
// holds when the object is destroyed (declare it at namespace scope: at program exit).
// Created by whoever writes into it first.
class ScratchDir {
public:
    explicit ScratchDir(const std::string& name);
    ~ScratchDir();
    ScratchDir(const ScratchDir&) = delete;
    ScratchDir& operator=(const ScratchDir&) = delete;

    const std::string& path() const { return path_; }
    // <path>/<sub>, emptied (or created) now.
    std::string fresh(const std::string& sub) const;
    // <path>/full: a device node like /dev/full (char 1:7; writes fail with ENOSPC), for tests
    // of outputs given a device, so that a faulty build can never replace the machine's
    // /dev/full. "" where this user may not make device nodes (not root).
    std::string full_device() const;

private:
    std::string path_;
};

}  // namespace exot_test
