#include "tests/support/clip_a.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "tests/support/test_support.h"

namespace exot_test {

std::string clip_a_frame_path(int i) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "/clip_a/frame_%04d.png", i);
    return fixtures_dir() + buf;
}

exot::Box clip_a_init_box() {
    std::ifstream f(fixtures_dir() + "/clip_a/init.txt");
    exot::Box b;
    char c;
    f >> b.x >> c >> b.y >> c >> b.w >> c >> b.h;
    return b;
}

exot::ReferenceTable clip_a_reference_frames() {
    return exot::read_reference_table(fixtures_dir() + "/clip_a/reference/frames.tsv");
}

double box_distance(const exot::Box& a, const exot::Box& b) {
    return std::max({std::fabs(a.x - b.x), std::fabs(a.y - b.y), std::fabs(a.w - b.w), std::fabs(a.h - b.h)});
}

}  // namespace exot_test
