#include "tests/support/scratch_dir.h"

#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <filesystem>

#include "tests/support/test_support.h"

namespace fs = std::filesystem;

namespace exot_test {

ScratchDir::ScratchDir(const std::string& name)
    : path_(testdata_dir() + "/" + name + "_" + std::to_string(::getpid())) {}

ScratchDir::~ScratchDir() { fs::remove_all(path_); }

std::string ScratchDir::fresh(const std::string& sub) const {
    const std::string d = path_ + "/" + sub;
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

std::string ScratchDir::full_device() const {
    fs::create_directories(path_);
    const std::string p = path_ + "/full";
    ::unlink(p.c_str());
    if (::mknod(p.c_str(), S_IFCHR | 0666, makedev(1, 7)) != 0) return "";
    return p;
}

}  // namespace exot_test
