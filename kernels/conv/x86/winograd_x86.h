// The Winograd tile transforms per ISA (the bodies: winograd_transforms.inc). Each namespace
// is compiled with its ISA's flags; winograd.cpp picks one by the active ISA.
#pragma once

#include <cstdint>

namespace exot {
namespace x86 {
#define EXOT_WINOGRAD_ENTRY_POINTS                                                                              \
    void winograd_input_tiles(int m, const float* in, int H, int W, int C, int pad, int tiles_x, int64_t T,    \
                              int64_t t0, int64_t t1, float* V, float* work);                                   \
    void winograd_output_tiles(int m, const float* Mp, int Ho, int Wo, int N, int tiles_x, int64_t T,          \
                               int64_t t0, int64_t t1, const float* bias, const float* residual, bool relu,     \
                               float* out, float* work);
namespace avx2 {
EXOT_WINOGRAD_ENTRY_POINTS
}
namespace avx512 {
EXOT_WINOGRAD_ENTRY_POINTS
}
namespace portable {
EXOT_WINOGRAD_ENTRY_POINTS
}
#undef EXOT_WINOGRAD_ENTRY_POINTS
}  // namespace x86
}  // namespace exot
