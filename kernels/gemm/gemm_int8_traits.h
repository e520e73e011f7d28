// The int8 kernel traits of the GEMM driver (gemm_driver.h): A rows quantised once per product (by
// each task for its rows, or for all rows first when N has several blocks; int8_quantize_rows:
// uint8 quads, one scale and one zero point per row, staged beside them), B in PackedInt8
// panels, int32 sums that the kernel dequantises in its store; K blocks always the driver's own
// (the sums are exact). Included only by baseline translation units.
#pragma once

#include <cstdint>

#include "engine/cpu_features.h"
#include "kernels/gemm/gemm_int8.h"
#include "kernels/gemm/gemm_portable_kernels.h"
#include "kernels/gemm/gemm_tile.h"
#include "kernels/gemm/x86/gemm_x86.h"

namespace exot {
namespace gemm_detail {

// The kernel for panels packed at `packed` (width, qmax) at the current level.
Int8Kernel int8_kernel(Isa packed, int width, int qmax);

struct Int8Gemm {
    using AWord = uint32_t;   // 4 uint8 (read through U8Quad)
    using BWord = uint32_t;
    using Tile = Int8Tile;
    using Kernel = Int8Kernel;
    static constexpr int kKPerWord = 4;
    static constexpr bool kFixedKBlocks = false;
    static constexpr bool kAInPlace = false;
    static constexpr bool kRowScales = true;

    static Kernel kernel(Isa packed, int width) { return int8_kernel(packed, width, int8_weight_qmax(packed)); }
    // The uint8 codes of a direct convolution's padded input, read a quad at a time.
    static const uint32_t* conv_input(const DirectConvA& a) { return reinterpret_cast<const uint32_t*>(a.in_u8); }

    static int64_t staged_stride(int64_t words) {
        int64_t ld = (words + 15) / 16 * 16;
        if ((ld * 4) % 1024 == 0) ld += 16;
        return ld;
    }
    static void convert_rows(const float* src, int64_t lds, int64_t rows, int64_t K, uint32_t* dst, int64_t ld,
                             float* scales, int32_t* zeros) {
        int8_quantize_rows(src, lds, rows, K, reinterpret_cast<uint8_t*>(dst), 4 * ld, scales, zeros);
    }
};

}  // namespace gemm_detail
}  // namespace exot
