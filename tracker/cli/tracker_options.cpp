#include "tracker/cli/tracker_options.h"

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <system_error>

#include "engine/thread_pool.h"
#include "tracker/eval/dataset.h"
#include "tracker/io/options_file.h"
#include "tracker/io/text_file.h"

namespace exot {

TrackerOptions tracker_options(const CliArgs& a) {
    TrackerOptions o;
    if (a.has("config")) read_options_file(a.str("config"), o);
    if (a.has("epsilon")) {
        o.epsilon = a.number("epsilon", 0);
        if (o.epsilon < 0) throw UsageError("--epsilon must be >= 0");
    }
    o.exit_window = a.integer("exit-window", o.exit_window, 1, 1 << 20);
    if (a.has("exit-threshold")) o.exit_threshold = a.number("exit-threshold", 0);
    o.exit_hold = a.integer("exit-hold", o.exit_hold, 0, 1);
    o.exit_frames_on = a.integer("exit-frames-on", o.exit_frames_on, 1, 1 << 20);
    o.exit_frames_off = a.integer("exit-frames-off", o.exit_frames_off, 1, 1 << 20);
    o.odin = !a.flag("no-odin");
    return o;
}

int default_threads() { return std::max(1, hardware_threads()); }

Box parse_box(const std::string& s, const std::string& what) {
    const std::vector<double> v = parse_number_list(s, what);
    if (v.size() != 4) throw UsageError(what + " needs 4 numbers x,y,w,h, got '" + s + "'");
    if (!(v[2] > 0) || !(v[3] > 0)) throw UsageError(what + " has zero or negative size: '" + s + "'");
    return Box{v[0], v[1], v[2], v[3]};
}

Box read_init_file(const std::string& dir) {
    const std::string path = dir + "/init.txt";
    std::error_code ec;
    if (!std::filesystem::exists(std::filesystem::symlink_status(path, ec)))
        throw UsageError("--init x,y,w,h is required (no " + path + ")");
    std::istringstream f(read_text_file(path, "the initial box file"));
    std::string line;
    if (!std::getline(f, line)) throw UsageError("--init x,y,w,h is required (" + path + " is empty)");
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    return parse_box(line, dir + "/init.txt");
}

std::string sequence_folder_of(const std::string& frames) {
    return std::filesystem::is_directory(frames + "/img") && is_sequence_folder(frames) ? frames : "";
}

Box initial_box(const CliArgs& a, const std::string& sequence_dir, const std::string& frames_folder) {
    if (a.has("init")) return parse_box(a.str("init"), "--init");
    if (!sequence_dir.empty()) {
        const Sequence seq = read_sequence(sequence_dir);
        if (seq.size() == 0 || !seq.present(0))
            throw UsageError(sequence_dir + ": the first frame has no ground-truth box; give --init x,y,w,h");
        return seq.ground_truth[0];
    }
    if (!frames_folder.empty()) return read_init_file(frames_folder);
    throw UsageError("--init x,y,w,h is required for a video or a camera");
}

Precision precision_option(const CliArgs& a) {
    Precision p = Precision::FP32;
    if (a.has("precision") && !parse_precision(a.str("precision"), &p))
        throw UsageError("--precision must be fp32, bf16, fp32-fast, bf16-fast or int8");
    require_precision(p);
    return p;
}

}  // namespace exot
