// The sine position encoding for any even hidden_dim (N_steps = hidden_dim / 2 per axis, as
// STARK builds it), against the cumulative-count formula on a padded mask.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "tests/support/position_encoding_reference.h"
#include "tracker/model/position_encoding.h"

using namespace exot;

TEST_CASE("sine position encoding for hidden_dim 32, 6, 2 and the default 256") {
    // 4x5 mask: column 4 and row 3 fully padded, one more padded cell.
    const int hf = 4, wf = 5;
    std::vector<uint8_t> m(hf * wf, 0);
    for (int i = 0; i < hf; ++i) m[i * wf + 4] = 1;
    for (int j = 0; j < wf; ++j) m[3 * wf + j] = 1;
    m[1 * wf + 2] = 1;
    for (int channels : {32, 6, 2, 256}) {
        CAPTURE(channels);
        const auto pos = sine_position_encoding(m.data(), hf, wf, channels);
        REQUIRE(pos.size() == size_t(hf * wf * channels));
        CHECK(exot_test::sine_position_encoding_error(pos.data(), m.data(), hf, wf, channels) < 2e-6);
    }
    // The default is the upstream 256 channels.
    CHECK(sine_position_encoding(m.data(), hf, wf) == sine_position_encoding(m.data(), hf, wf, kPosChannels));
    // Writing into a caller's buffer touches exactly hf * wf * channels floats.
    std::vector<float> buf(hf * wf * 32 + 1, -7.f);
    sine_position_encoding(m.data(), hf, wf, buf.data(), 32);
    CHECK(buf.back() == -7.f);
    CHECK(std::vector<float>(buf.begin(), buf.end() - 1) == sine_position_encoding(m.data(), hf, wf, 32));
    CHECK_THROWS_AS(sine_position_encoding(m.data(), hf, wf, 31), std::invalid_argument);
    CHECK_THROWS_AS(sine_position_encoding(m.data(), hf, wf, 0), std::invalid_argument);
}
