#include "tests/support/cli_runner.h"

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>

namespace exot_test {

std::string exot_bin() {
    const char* e = std::getenv("EXOT_BIN");
    return (e && *e) ? e : std::string(EXOT_BINARY_DIR) + "/exot";
}

std::string quoted(const std::string& s) { return "'" + s + "'"; }

int run(const std::string& cmd, std::string* output) {
    std::string full = cmd + " 2>&1";
    FILE* p = ::popen(full.c_str(), "r");
    if (!p) return -1;
    char buf[4096];
    std::string out;
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    int st = ::pclose(p);
    if (output) *output = out;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

int run_exot(const std::string& args, std::string* output) {
    return run(quoted(exot_bin()) + " " + args, output);
}

}  // namespace exot_test
