// exot: the command-line front end. Every failure ends in one line on stderr and a non-zero
// exit code: 1 for bad input or a runtime error, 2 for bad usage.
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>
#include <string>

#include "tracker/cli/commands.h"
#include "tracker/cli/args.h"

namespace {

const char* kUsage =
    "usage: exot COMMAND [options]\n"
    "  info WEIGHTS.exot        describe and verify a weights file\n"
    "  info --cpu               the CPU features the kernels dispatch on\n"
    "  track --weights W (--frames DIR|VIDEO | --camera N) [--out results.tsv] [--jsonl] [--visualize OUT]\n"
    "  calibrate --weights W --data DIR [--out options.txt]   choose epsilon and the exit threshold\n"
    "  eval --weights W --dataset trek150|rmot --root DIR --out DIR   benchmark metrics and exit metrics\n"
    "  bench --weights W [--frames DIR] [--threads N] [--json FILE]   latency per frame and per block\n"
    "  trax --weights W           serve the tracker to a TraX client (VOT toolkit) on stdin/stdout or TRAX_SOCKET\n"
    "run 'exot COMMAND --help' for a command's options, 'exot --version' for the version\n";

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
        std::fputs(kUsage, argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    if (!std::strcmp(argv[1], "--version")) {
        std::printf("exot %s\n", EXOT_VERSION);
        return 0;
    }
    const std::string cmd = argv[1];
    try {
        if (cmd == "info") return exot::cmd_info(argc - 2, argv + 2);
        if (cmd == "track") return exot::cmd_track(argc - 2, argv + 2);
        if (cmd == "bench") return exot::cmd_bench(argc - 2, argv + 2);
        if (cmd == "calibrate") return exot::cmd_calibrate(argc - 2, argv + 2);
        if (cmd == "eval") return exot::cmd_eval(argc - 2, argv + 2);
        if (cmd == "trax") return exot::cmd_trax(argc - 2, argv + 2);
        std::fprintf(stderr, "exot: unknown command '%s' (run 'exot --help' for the commands)\n", cmd.c_str());
        return 2;
    } catch (const std::bad_alloc&) {
        // Sizes come from the weights' config and the frames; say so instead of "std::bad_alloc".
        std::fprintf(stderr, "exot %s: out of memory\n", cmd.c_str());
        return 1;
    } catch (const exot::UsageError& e) {
        std::fprintf(stderr, "exot %s: %s\n", cmd.c_str(), e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "exot %s: %s\n", cmd.c_str(), e.what());
        return 1;
    }
}
