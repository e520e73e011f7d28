// `exot track`: follow the target through a folder of frames and write results.tsv.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "engine/thread_pool.h"
#include "tracker/cli.h"
#include "tracker/cli_args.h"
#include "tracker/cli_common.h"
#include "tracker/exot_tracker.h"
#include "tracker/frame_folder.h"
#include "tracker/reference_frames.h"
#include "tracker/results_table.h"
#include "tracker/tensor_dump.h"

namespace exot {
namespace {

const char* kTrackUsage =
    "usage: exot track --weights W.exot --frames DIR --init x,y,w,h --out results.tsv\n"
    "                  [--threads N] [--epsilon E] [--exit-window W] [--exit-threshold PHI] [--no-odin]\n"
    "                  [--config OPTIONS.txt] [--dump DIR] [--replay REF.tsv] [--quiet]\n"
    "--config reads odin_epsilon, exit_threshold, exit_window ('key = value' lines, as written by\n"
    "'exot calibrate --out'); --epsilon, --exit-window and --exit-threshold override it.";

struct ReplayStats {
    int frames = 0, agree = 0;
    double box_err = 0, conf_err = 0, score_err = 0;  // worst, box in units of the crop size
};

}  // namespace

int cmd_track(int argc, char** argv) {
    CliArgs a(argc, argv, {"weights", "frames", "init", "out", "threads", "epsilon", "exit-window", "exit-threshold",
                           "dump", "replay", "config"},
              {"no-odin", "quiet", "help"});
    if (a.flag("help")) {
        std::puts(kTrackUsage);
        return 0;
    }
    const std::string weights = a.required("weights"), frames_dir = a.required("frames"), out = a.required("out");
    const TrackerOptions opt = tracker_options(a);
    set_num_threads(a.integer("threads", default_threads(), 1, 256));
    const std::vector<std::string> frames = list_frames(frames_dir);
    const Box init = a.has("init") ? parse_box(a.str("init"), "--init") : read_init_file(frames_dir);

    TrackerOptions o = opt;
    o.keep_intermediates = a.has("dump");
    ExotTracker tracker(ExotWeights::load(weights), o);
    if (!tracker.exit_aware())
        std::fprintf(stderr, "exot track: note: the weights have no OOD head; tracking without exit-awareness\n");
    const bool quiet = a.flag("quiet");
    ReferenceTable ref;
    const bool replay = a.has("replay");
    if (replay) ref = read_reference_table(a.str("replay"));

    ResultsWriter results(out);
    FrameResult r = tracker.initialize(load_frame(frames[0]), init);
    results.write(r);
    if (!quiet) std::printf("%s\n%s\n", frame_table_header(), format_frame_line(r).c_str());
    std::vector<double> ms;
    ReplayStats rs;
    for (size_t i = 1; i < frames.size(); ++i) {
        const Image img = load_frame(frames[i]);
        if (replay) {
            if (i - 1 >= ref.rows.size()) break;
            const size_t k = i - 1;
            if (static_cast<size_t>(ref.at(k, "frame")) != i)
                throw std::runtime_error(a.str("replay") + ": row " + std::to_string(k + 1) + " is not frame " +
                                         std::to_string(i));
            const Box state{ref.at(k, "crop_x"), ref.at(k, "crop_y"), ref.at(k, "crop_w"), ref.at(k, "crop_h")};
            r = tracker.track_from(img, state, ref.at(k, "template_updated") != 0);
            const double crop = tracker.network().config().search_size / ref.at(k, "resize_factor");
            const double be = std::max({std::fabs(r.box.x - ref.at(k, "x")), std::fabs(r.box.y - ref.at(k, "y")),
                                        std::fabs(r.box.w - ref.at(k, "w")), std::fabs(r.box.h - ref.at(k, "h"))}) / crop;
            const double ce = std::fabs(r.conf - ref.at(k, "conf_score"));
            const double se = std::fabs(r.f_max - ref.at(k, "f_max")) / std::max(1.0, std::fabs(ref.at(k, "f_max")));
            ++rs.frames;
            rs.agree += be <= 2e-4 && ce <= 1e-4 && se <= 1e-4;
            rs.box_err = std::max(rs.box_err, be);
            rs.conf_err = std::max(rs.conf_err, ce);
            rs.score_err = std::max(rs.score_err, se);
        } else {
            r = tracker.track(img);
        }
        results.write(r);
        ms.push_back(r.ms);
        if (!quiet) std::printf("%s\n", format_frame_line(r).c_str());
        if (a.has("dump") && i == 1) {
            const OdinStepView odin = tracker.odin_step();
            write_dump(a.str("dump"), collect_dump(tracker.network(), &odin));
        }
    }
    std::sort(ms.begin(), ms.end());
    const double median = ms.empty() ? 0 : ms[ms.size() / 2];
    std::printf("tracked %zu frames (%zu after initialisation), median frame %.1f ms (%.1f fps), %d threads -> %s\n",
                frames.size(), ms.size(), median, median > 0 ? 1000.0 / median : 0.0, num_threads(), out.c_str());
    std::printf("exit decision: epsilon %g, moving average over %d frames, exit below %g\n", tracker.epsilon(),
                tracker.exit_decision().window(), tracker.exit_decision().threshold());
    if (replay)
        std::printf("replay: %d/%d frames agree with the reference (box <= 2e-4 of the crop, conf and score <= 1e-4); "
                    "worst: box %.3g of the crop, conf %.3g, score %.3g\n",
                    rs.agree, rs.frames, rs.box_err, rs.conf_err, rs.score_err);
    return 0;
}

}  // namespace exot
