#include "tests/support/scratch_dir.h"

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

}  // namespace exot_test
