// The bf16 kernel traits of the GEMM driver (gemm_driver.h): each task converts its A rows to
// bf16 pairs, B in vdpbf16ps panels (PackedBf16), K blocks always the driver's own (the bf16
// rounding of the operands is far larger than any difference between summation orders).
// Included only by baseline translation units.
#pragma once

#include <cstdint>

#include "engine/cpu_features.h"
#include "kernels/gemm/gemm_bf16.h"
#include "kernels/gemm/gemm_portable_kernels.h"
#include "kernels/gemm/gemm_tile.h"
#include "kernels/gemm/x86/gemm_x86.h"

namespace exot {
namespace gemm_detail {

struct Bf16Gemm {
    using AWord = uint32_t;   // a bf16 pair (read through Bf16Pair)
    using BWord = uint32_t;
    using Tile = Bf16Tile;
    using Kernel = Bf16Kernel;
    static constexpr int kKPerWord = 2;
    static constexpr bool kFixedKBlocks = false;
    static constexpr bool kRowScales = false;
    static constexpr bool kAInPlace = false;

    static Kernel kernel(Isa, int) { return bf16_available() ? gemm_bf16_kernel_avx512() : gemm_bf16_kernel_portable(); }
    static const uint32_t* conv_input(const DirectConvA& a) { return reinterpret_cast<const uint32_t*>(a.in_bf16); }

    // Row stride of the staged A in words: at least `words`, not a multiple of 1 KiB (rows a
    // multiple of 4 KiB apart would share L1 sets).
    static int64_t staged_stride(int64_t words) {
        int64_t ld = (words + 15) / 16 * 16;
        if ((ld * 4) % 1024 == 0) ld += 16;
        return ld;
    }
    // rows x K floats -> bf16 pairs, ld words per row (an odd K padded with a zero).
    static void convert_rows(const float* src, int64_t lds, int64_t rows, int64_t K, uint32_t* dst, int64_t ld) {
        bf16_convert_rows(src, lds, rows, K, reinterpret_cast<uint16_t*>(dst), 2 * ld);
    }
};

}  // namespace gemm_detail
}  // namespace exot
