#include "tests/support/synthetic_sequence.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "tests/support/stb_write.h"
#include "tests/support/synthetic_frames.h"

namespace exot_test {

void write_trek_sequence(const std::string& dir, const SyntheticSequence& s) {
    std::filesystem::create_directories(dir + "/img");
    std::ofstream gt(dir + "/groundtruth_rect.txt");
    uint32_t rng = s.seed;
    std::vector<uint8_t> px(size_t(s.width) * s.height * 3);
    for (int i = 0; i < s.frames; ++i) {
        draw_noisy_gradient(px, s.width, s.height, 2, 1, &rng);
        const bool vis = s.visible(i);
        if (vis) draw_checker_square(px, s.width, s.x(i), s.y(i), s.side, 4);
        if (!(s.omit_first_gt_line && i == 0)) {
            if (vis)
                gt << s.x(i) << "," << s.y(i) << "," << s.side << "," << s.side << "\n";
            else
                gt << "-1,-1,-1,-1\n";
        }
        char name[64];
        std::snprintf(name, sizeof name, "/img/%08d.png", i + 1);
        if (stbi_write_png((dir + name).c_str(), s.width, s.height, 3, px.data(), s.width * 3) == 0)
            throw std::runtime_error(dir + name + ": cannot write the frame");
    }
    if (!gt.flush()) throw std::runtime_error(dir + "/groundtruth_rect.txt: cannot write");
}

}  // namespace exot_test
