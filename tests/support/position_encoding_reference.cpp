#include "tests/support/position_encoding_reference.h"

#include <algorithm>
#include <cmath>

namespace exot_test {

double sine_position_encoding_error(const float* pos, const uint8_t* m, int hf, int wf, int channels) {
    const int half = channels / 2;
    double err = 0;
    for (int i = 0; i < hf; ++i)
        for (int j = 0; j < wf; ++j) {
            int ycount = 0, ytotal = 0, xcount = 0, xtotal = 0;
            for (int k = 0; k < hf; ++k) ytotal += !m[k * wf + j], ycount += (k <= i) && !m[k * wf + j];
            for (int k = 0; k < wf; ++k) xtotal += !m[i * wf + k], xcount += (k <= j) && !m[i * wf + k];
            const double ye = 2 * M_PI * ycount / (ytotal + 1e-6), xe = 2 * M_PI * xcount / (xtotal + 1e-6);
            const float* p = pos + (i * wf + j) * channels;
            for (int c = 0; c < half; ++c) {
                err = std::max(err, std::abs(p[c] - ((c % 2) ? std::cos(ye) : std::sin(ye))));
                err = std::max(err, std::abs(p[half + c] - ((c % 2) ? std::cos(xe) : std::sin(xe))));
            }
        }
    return err;
}

}  // namespace exot_test
