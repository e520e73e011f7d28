// The done-when of the robot loop: examples/robot_example (written against the public API and
// the README only) follows the plate on data/demo with the demo model, steers only on measured
// frames, stops when the tracker says the target exited and resumes on its return, survives a
// corrupt frame in the middle of the sequence (--skip-bad-frames) and gets its timestamps. Its
// decisions are checked frame by frame against `exot track --jsonl` on the same frames.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "tests/support/cli_runner.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/test_support.h"

namespace fs = std::filesystem;
using namespace exot_test;

namespace {
const ScratchDir scratch("robot_example");
}

TEST_CASE("robot_example on belt-01 with a corrupt frame: steers only on measured frames, stops and resumes") {
    const std::string example = std::string(EXOT_BINARY_DIR) + "/examples/robot_example";
    if (!file_exists(example)) {
        MESSAGE("skipped: the examples are not built (EXOT_BUILD_EXAMPLES=OFF)");
        return;
    }
    const std::string model = std::string(EXOT_SOURCE_DIR) + "/models/exot-s.exot";
    const std::string src = std::string(EXOT_SOURCE_DIR) + "/data/demo/belt-01-yellow_bowl";
    const std::string seq = scratch.fresh("belt");
    fs::create_directories(seq + "/img");
    for (const auto& e : fs::directory_iterator(src + "/img")) fs::copy_file(e.path(), seq + "/img/" + e.path().filename().string());
    fs::copy_file(src + "/groundtruth_rect.txt", seq + "/groundtruth_rect.txt");
    std::vector<uint8_t> bytes = read_bytes(seq + "/img/000075.jpg");
    bytes.resize(bytes.size() / 4);  // a JPEG cut short in the middle of the sequence
    write_bytes(seq + "/img/000075.jpg", bytes);

    const std::string ex_out = scratch.path() + "/example.txt", js_out = scratch.path() + "/track.jsonl";
    std::string out;
    const std::string cam = " --intrinsics 600,600,320,240 --depth 0.5";
    REQUIRE(run(quoted(example) + " " + quoted(model) + " " + quoted(seq) + " --skip-bad-frames" + cam + " >" +
                    quoted(ex_out),
                &out) == 0);
    REQUIRE(run("(" + quoted(exot_bin()) + " track --weights " + quoted(model) + " --frames " + quoted(seq) +
                    " --threads 2 --quiet --skip-bad-frames --jsonl" + cam + " >" + quoted(js_out) + " 2>/dev/null)",
                &out) == 0);
    const std::string check = scratch.path() + "/check.py";
    write_text(check, R"(import json, re, sys
ex = open(sys.argv[1]).read().splitlines()
recs = [json.loads(l) for l in open(sys.argv[2])]
frames = {o['frame']: o for o in recs if 'event' not in o and o['frame'] > 0}
steer = {}
for l in ex:
    m = re.match(r'frame +(\d+): steer dx +([-+0-9.]+) dy +([-+0-9.]+) m', l)
    if m: steer[int(m.group(1))] = (float(m.group(2)), float(m.group(3)))
stops = [int(m.group(1)) for l in ex for m in [re.match(r'frame +(\d+): target left the view -> stop', l)] if m]
backs = [int(m.group(1)) for l in ex for m in [re.match(r'frame +(\d+): target back in view -> follow', l)] if m]
tracking = {f for f, o in frames.items() if o['state'] == 'tracking'}
assert set(steer) == tracking, sorted(set(steer) ^ tracking)
for f, (x, y) in steer.items():
    assert abs(x - frames[f]['offset_m']['x']) < 6e-5 and abs(y - frames[f]['offset_m']['y']) < 6e-5, f
assert stops == [o['frame'] for o in recs if o.get('event') == 'exit'], stops
assert backs == [o['frame'] for o in recs if o.get('event') == 'return'], backs
assert stops and backs, (stops, backs)
following = True
for f in sorted(frames):
    if f in stops: following = False
    if f in backs: following = True
    if f in steer: assert following, f
assert sum(1 for l in ex if l.startswith('skipped a frame that cannot be read') and '000075.jpg' in l) == 1
errs = [o for o in recs if o.get('event') == 'frame_error']
assert len(errs) == 1 and errs[0]['name'] == '000075.jpg', errs
assert recs[-1]['event'] == 'end' and recs[-1]['frame_errors'] == 1
done = [l for l in ex if l.startswith('done:')][0]
assert done.startswith('done: 148 frames tracked'), done
lat = [l for l in ex if 'capture to result' in l][0]
assert float(re.search(r'capture to result ([0-9.]+) ms', lat).group(1)) > 0, lat
print('ok', len(steer), 'steered', len(frames) - len(steer), 'not measured', 'stops', stops, 'returns', backs)
)");
    std::string py;
    const int rc = run(quoted(EXOT_PYTHON) + " " + quoted(check) + " " + quoted(ex_out) + " " + quoted(js_out), &py);
    INFO(py);
    CHECK(rc == 0);
    MESSAGE(py);
}
