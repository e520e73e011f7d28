#include "tracker/model/ood_head_input.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace exot {

void sim_feat_normalize(const float* opt, int tokens, int channels, float* x, float* l1norm) {
    if (!opt || !x) throw std::invalid_argument("sim_feat_normalize: null buffer");
    if (tokens < 0 || channels < 0) throw std::invalid_argument("sim_feat_normalize: negative size");
    // Sums in double: 400 terms, independent of the order the tokens are added in.
    std::vector<double> sum(size_t(channels), 0.0);
    for (int t = 0; t < tokens; ++t)
        for (int c = 0; c < channels; ++c) sum[size_t(c)] += std::fabs(double(opt[int64_t(t) * channels + c]));
    std::vector<float> den(static_cast<size_t>(channels));
    for (int c = 0; c < channels; ++c) {
        den[size_t(c)] = std::max(static_cast<float>(sum[size_t(c)]), 1e-12f);
        if (l1norm) l1norm[c] = static_cast<float>(sum[size_t(c)]);
    }
    for (int t = 0; t < tokens; ++t)
        for (int c = 0; c < channels; ++c) {
            const int64_t i = int64_t(t) * channels + c;
            x[i] = opt[i] / den[size_t(c)];
        }
}

}  // namespace exot
