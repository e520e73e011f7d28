// The exot subcommands; each returns the process exit code (0 ok, 1 runtime error, 2 usage).
#pragma once

namespace exot {

int cmd_info(int argc, char** argv);
int cmd_track(int argc, char** argv);
int cmd_bench(int argc, char** argv);  // tracker/cli/cmd_bench.cpp
int cmd_calibrate(int argc, char** argv);
int cmd_eval(int argc, char** argv);
int cmd_trax(int argc, char** argv);  // tracker/cli/cmd_trax.cpp

}  // namespace exot
