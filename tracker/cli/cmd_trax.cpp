// `exot trax`: the tracker as a TraX server (protocol version 3, as libtrax and the VOT
// toolkit speak it), over stdin/stdout or, when TRAX_SOCKET is set, a TCP connection to the
// client. The messages are tracker/io/trax_message.h; this file is the session: hello, then
// initialize / frame / quit from the client, each initialize and frame answered by a state.
#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "engine/thread_pool.h"
#include "tracker/cli/args.h"
#include "tracker/cli/commands.h"
#include "tracker/cli/tracker_options.h"
#include "tracker/core/tracking_loop.h"
#include "tracker/io/trax_image.h"
#include "tracker/io/trax_message.h"
#include "tracker/io/trax_stream.h"

namespace exot {
namespace {

const char* kTraxUsage =
    "usage: exot trax --weights W.exot [--threads N] [--precision P] [--config OPTIONS.txt]\n"
    "                 [--epsilon E] [--exit-window W] [--exit-threshold PHI] [--exit-hold 0|1] [--no-odin]\n"
    "                 [--connect-timeout S]\n"
    "Serves the tracker to a TraX client (protocol version 3, e.g. the VOT toolkit) over stdin/stdout;\n"
    "with TRAX_SOCKET=PORT (or HOST:PORT) set it connects to the client listening there instead.\n"
    "Announces trax.region=rectangle, trax.image=path;memory;buffer, trax.channels=color. Each\n"
    "initialize and frame is answered by a state message: the box x,y,w,h in image pixels and the\n"
    "properties confidence (0 when the exit flag is up, else tanh((score_avg - phi) / 2), in 0..1),\n"
    "exot.exit, exot.held and exot.score_avg. A malformed message ends the session: a quit with\n"
    "trax.reason is sent when possible, the reason goes to stderr, the exit code is 1.\n"
    "--weights      the model file (.exot)\n"
    "--threads N    threads of the network (default: the machine's hardware threads)\n"
    "--precision    fp32 (default, the parity mode), bf16 (AVX512_BF16 only), fp32-fast, bf16-fast or int8\n"
    "--config FILE  odin_epsilon, exit_threshold, exit_window ('key = value' lines, as\n"
    "               'exot calibrate --out' writes them); the options below override it\n"
    "--epsilon E    the ODIN step (default: the weights file's)\n"
    "--exit-window W        frames in the moving average of the perturbed score (default: the file's)\n"
    "--exit-threshold PHI   exit when that average is below PHI (default: the file's)\n"
    "--exit-hold 0|1        1: hold the search state where the target was last seen on frames scored\n"
    "                       below PHI (default: the file's exit_hold)\n"
    "--no-odin      skip the ODIN perturbation (the exit decision then uses the plain score)\n"
    "--connect-timeout S    with TRAX_SOCKET: seconds to keep trying to reach the client (default 30)";

// The `confidence` of a state: the exit-aware presence. 0 while the tracker says the target has
// left (moving average of S(x_hat) below phi); above phi it grows with the margin, reaching 0.76
// at phi + 2 (a monotone map of the same average, so thresholding it sweeps the exit decision).
// Weights without an OOD head: the template-update confidence (sigmoid of the score head).
double presence_confidence(const FrameResult& r, const TrackingLoop& t) {
    double c;
    if (!t.exit_aware())
        c = r.conf;
    else if (r.exit)
        c = 0;
    else
        c = std::tanh((r.score_avg - t.exit_decision().threshold()) / 2);
    return std::isfinite(c) ? std::clamp(c, 0.0, 1.0) : 0.0;
}

std::string number(double v, const char* fmt = "%.9g") {
    char buf[64];
    std::snprintf(buf, sizeof buf, fmt, v);
    return buf;
}

trax::Message state_message(const FrameResult& r, const TrackingLoop& t, bool initial) {
    trax::Message m;
    m.type = trax::MessageType::State;
    m.arguments.push_back(trax::format_rectangle({r.box.x, r.box.y, r.box.w, r.box.h}));
    m.properties.emplace_back("confidence", initial ? "1" : number(presence_confidence(r, t), "%.6g"));
    m.properties.emplace_back("exot.exit", r.exit ? "1" : "0");
    m.properties.emplace_back("exot.held", r.held ? "1" : "0");
    if (!initial && std::isfinite(r.score_avg)) m.properties.emplace_back("exot.score_avg", number(r.score_avg));
    return m;
}

Image read_image_argument(const std::string& arg) {
    return image_from_trax_argument(trax::parse_image_argument(arg));
}

void expect_arguments(const trax::Message& m, size_t n, const char* what) {
    if (m.arguments.size() != n)
        throw trax::ProtocolError(std::string(trax::message_name(m.type)) + " has " + std::to_string(m.arguments.size()) +
                                  " arguments; expected " + std::to_string(n) + " (" + what + ")");
}

}  // namespace

int cmd_trax(int argc, char** argv) {
    CliArgs a(argc, argv,
              {"weights", "threads", "precision", "config", "epsilon", "exit-window", "exit-threshold", "exit-hold",
               "connect-timeout"},
              {"no-odin", "help"});
    if (a.flag("help")) {
        std::puts(kTraxUsage);
        return 0;
    }
    if (!a.positional().empty()) throw UsageError("unexpected argument '" + a.positional()[0] + "'");
    const std::string weights_path = a.required("weights");
    const Precision precision = precision_option(a);
    const TrackerOptions opt = tracker_options(a);
    set_num_threads(a.integer("threads", default_threads(), 1, 256));
    const double connect_timeout = a.number("connect-timeout", 30);
    if (!(connect_timeout >= 0)) throw UsageError("--connect-timeout must be >= 0");
    // A client that goes away makes a write fail with EPIPE, reported as an error, not a signal.
    std::signal(SIGPIPE, SIG_IGN);

    // The model first: a bad file is reported before the client is greeted.
    TrackingLoop tracker(ExotWeights::load(weights_path, precision), opt);
    const char* socket = std::getenv("TRAX_SOCKET");
    std::unique_ptr<TraxStream> stream =
        socket && *socket ? TraxStream::connect(socket, connect_timeout) : std::make_unique<TraxStream>();

    trax::Message hello;
    hello.type = trax::MessageType::Hello;
    hello.properties = {{"trax.version", "3"},
                        {"trax.name", "exot"},
                        {"trax.identifier", std::string("exot-") + EXOT_VERSION},
                        {"trax.description", "EXOT exit-aware tracker (STARK + ODIN out-of-distribution head)"},
                        {"trax.region", "rectangle"},
                        {"trax.image", "path;memory;buffer"},
                        {"trax.channels", "color"}};
    stream->write(trax::format_message(hello));

    int frame_w = 0, frame_h = 0;
    long frames = 0;
    try {
        std::string line;
        while (true) {
            if (!stream->read_line(&line))
                throw trax::ProtocolError("the client closed " + stream->describe() + " without sending quit");
            trax::Message m;
            if (!trax::parse_message(line, &m)) continue;  // not a TraX line: the protocol lets it pass
            if (m.type == trax::MessageType::Quit) {
                expect_arguments(m, 0, "none");
                std::fprintf(stderr, "exot trax: quit after %ld frames\n", frames);
                return 0;
            }
            if (m.type == trax::MessageType::Initialize) {
                expect_arguments(m, 2, "the color image and the region");
                const Image img = read_image_argument(m.arguments[0]);
                const std::array<double, 4> r = trax::parse_rectangle(m.arguments[1]);
                FrameResult res;
                try {
                    res = tracker.initialize(img, Box{r[0], r[1], r[2], r[3]});
                } catch (const std::invalid_argument& e) {
                    throw trax::ProtocolError(std::string("initialize: ") + e.what());
                }
                frame_w = img.width;
                frame_h = img.height;
                stream->write(trax::format_message(state_message(res, tracker, true)));
                ++frames;
            } else if (m.type == trax::MessageType::Frame) {
                if (!tracker.initialized()) throw trax::ProtocolError("frame before initialize");
                expect_arguments(m, 1, "the color image");
                const Image img = read_image_argument(m.arguments[0]);
                if (img.width != frame_w || img.height != frame_h)
                    throw trax::ProtocolError("frame is " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                                              ", the initialisation frame was " + std::to_string(frame_w) + "x" +
                                              std::to_string(frame_h) + " (send initialize for a new sequence)");
                stream->write(trax::format_message(state_message(tracker.track(img), tracker, false)));
                ++frames;
            } else {
                throw trax::ProtocolError(std::string("'") + trax::message_name(m.type) +
                                          "' is a server's message; a client sends initialize, frame or quit");
            }
        }
    } catch (const std::exception& e) {
        // Tell the client why, if it is still there, then end with the reason on stderr.
        trax::Message quit;
        quit.type = trax::MessageType::Quit;
        quit.properties = {{"trax.reason", e.what()}};
        try {
            stream->write(trax::format_message(quit));
        } catch (...) {
        }
        if (dynamic_cast<const trax::ProtocolError*>(&e)) throw std::runtime_error(std::string("TraX protocol error: ") + e.what());
        throw;
    }
}

}  // namespace exot
