// Running shell commands and the `exot` binary under test, capturing what they print.
#pragma once

#include <string>

namespace exot_test {

// The exot binary under test ($EXOT_BIN, else the build tree's).
std::string exot_bin();

// 's' in single quotes for sh (the paths the tests make hold no quote).
std::string quoted(const std::string& s);

// Runs a shell command; returns its exit status (-1 when it did not exit) and its stdout and
// stderr merged into *output.
int run(const std::string& cmd, std::string* output);

// Runs `exot ARGS` the same way.
int run_exot(const std::string& args, std::string* output);

}  // namespace exot_test
