// The sine position encoding computed directly from its definition (DETR / STARK: per axis,
// 2*pi times the count of unpadded cells up to this one over the count in the row or column,
// then sin/cos pairs), for checking the engine's cumulative-sum implementation.
#pragma once

#include <cstdint>

namespace exot_test {

// Largest |pos - direct formula| over an hf x wf map: `channels` floats per cell, the first
// half encoding y, the second x; mask: 1 = padding.
double sine_position_encoding_error(const float* pos, const uint8_t* mask, int hf, int wf, int channels);

}  // namespace exot_test
