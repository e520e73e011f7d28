// `exot info WEIGHTS` describes and verifies a weights file; `exot info --cpu` the processor.
#include <cstdio>

#include "engine/cpu_features.h"
#include "tracker/cli/commands.h"
#include "tracker/cli/args.h"
#include "tracker/model/model_config.h"
#include "tracker/model/param_spec.h"
#include "weights_format/weights_file.h"

namespace exot {
namespace {

const char* kInfoUsage =
    "usage: exot info WEIGHTS.exot | exot info --cpu [WEIGHTS.exot]\n"
    "WEIGHTS.exot: prints the model's architecture, tracker defaults and parameter count after\n"
    "verifying the file (layout, bounds, checksums, finite values, shapes against the config).\n"
    "--cpu: the CPU features the kernels dispatch on (AVX2, AVX-512, AVX512_BF16, ...) and the ISA chosen.";

}  // namespace

int cmd_info(int argc, char** argv) {
    CliArgs args(argc, argv, {}, {"cpu", "help"});
    if (args.flag("help")) {
        std::puts(kInfoUsage);
        return 0;
    }
    if (args.flag("cpu")) {
        std::printf("%s", describe_cpu().c_str());
        if (args.positional().empty()) return 0;
    }
    if (args.positional().size() != 1) throw UsageError("usage: exot info WEIGHTS.exot | exot info --cpu");
    const std::string path = args.positional()[0];
    WeightsFile f(path);
    const ExotConfig cfg = parse_exot_config(f.config());
    check_params(f, cfg);
    const ParamCount pc = count_params(f);
    std::printf("%s: EXOT weights, format version %u\n", path.c_str(), f.version());
    std::printf("%s", describe_config(cfg).c_str());
    std::printf("  tensors          %zu\n", f.tensors().size());
    std::printf("  parameters       %lld learnable (%lld values with batch-norm statistics)\n",
                static_cast<long long>(pc.parameters), static_cast<long long>(pc.state_values));
    std::printf("  size             %.1f MB of tensor data, %.1f MB file\n", pc.bytes / 1e6, f.file_size() / 1e6);
    std::printf("  verified         yes (layout, bounds, checksums, finite values, shapes match the config)\n");
    return 0;
}

}  // namespace exot
