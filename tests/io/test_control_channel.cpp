// The --control channel: the line parser, and the reader thread on a real FIFO and pipe.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/scratch_dir.h"
#include "tests/support/test_support.h"
#include "tracker/io/control_channel.h"

using namespace exot;
using exot_test::contains;

namespace {
const exot_test::ScratchDir scratch("control_channel");

std::vector<ControlCommand> take_n(ControlChannel& ch, size_t n) {
    std::vector<ControlCommand> got;
    for (int i = 0; i < 200 && got.size() < n; ++i) {
        for (ControlCommand& c : ch.take()) got.push_back(std::move(c));
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return got;
}
}  // namespace

TEST_CASE("control commands: init, reset, quit; everything else refused with the reason") {
    ControlCommand c = parse_control_command("init 10,20.5,30,40\r\n");
    CHECK(c.kind == ControlCommand::Init);
    CHECK(c.box.x == 10);
    CHECK(c.box.y == 20.5);
    CHECK(c.box.h == 40);
    CHECK(parse_control_command("  init 1, 2, 3, 4 ").kind == ControlCommand::Init);
    CHECK(parse_control_command("reset").kind == ControlCommand::Reset);
    CHECK(parse_control_command("quit").kind == ControlCommand::Quit);
    CHECK(parse_control_command("").error.empty());
    CHECK(parse_control_command("# a comment").error.empty());
    CHECK(contains(parse_control_command("jump").error, "unknown command 'jump'"));
    CHECK(contains(parse_control_command("init 1,2,3").error, "x,y,w,h"));
    CHECK(contains(parse_control_command("init 1,2,3,4,5").error, "exactly 4"));
    CHECK(contains(parse_control_command("init 1,2,0,4").error, "zero or negative size"));
    CHECK(contains(parse_control_command("init 1,2,nan,4").error, "finite"));
    CHECK(contains(parse_control_command("quit now").error, "takes no argument"));
}

TEST_CASE("a FIFO: commands arrive in order, a writer closing does not end the channel") {
    std::filesystem::create_directories(scratch.path());
    const std::string fifo = scratch.path() + "/ctl";
    ::unlink(fifo.c_str());
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    ControlChannel ch(fifo);  // no writer yet: must not block
    for (const char* text : {"init 1,2,3,4\nres", "et\n", "quit\n"}) {
        const int w = ::open(fifo.c_str(), O_WRONLY);
        REQUIRE(w >= 0);
        REQUIRE(::write(w, text, std::string(text).size()) == ssize_t(std::string(text).size()));
        ::close(w);
    }
    const std::vector<ControlCommand> got = take_n(ch, 3);
    REQUIRE(got.size() == 3);
    CHECK(got[0].kind == ControlCommand::Init);
    CHECK(got[1].kind == ControlCommand::Reset);
    CHECK(got[2].kind == ControlCommand::Quit);
    CHECK(ch.take().empty());
}

TEST_CASE("a regular file or a missing path is refused") {
    std::filesystem::create_directories(scratch.path());
    const std::string file = scratch.path() + "/plain.txt";
    exot_test::write_text(file, "quit\n");
    CHECK(contains(exot_test::error_of([&] { ControlChannel c(file); }), "a regular file, not a FIFO"));
    CHECK(contains(exot_test::error_of([&] { ControlChannel c(scratch.path() + "/missing"); }), "mkfifo"));
}
