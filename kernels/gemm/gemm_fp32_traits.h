// The fp32 kernel traits of the GEMM driver (gemm_driver.h): A read in place as floats, B in
// float panels 32 wide (AVX-512) or 16 (AVX2, portable), K blocks fixed by the caller when
// asked (GemmEpilogue::k_block). Included only by baseline translation units.
#pragma once

#include <algorithm>

#include "engine/cpu_features.h"
#include "kernels/gemm/gemm.h"
#include "kernels/gemm/gemm_portable_kernels.h"
#include "kernels/gemm/gemm_tile.h"
#include "kernels/gemm/x86/gemm_x86.h"

namespace exot {
namespace gemm_detail {

struct Fp32Gemm {
    using AWord = float;
    using BWord = float;
    using Tile = GemmTile;
    using Kernel = GemmKernel;
    static constexpr int kKPerWord = 1;
    static constexpr bool kFixedKBlocks = true;
    static constexpr bool kRowScales = false;
    static constexpr bool kAInPlace = true;

    // The best kernel that both the CPU (within the ISA limit) and the panel width allow.
    static Kernel kernel(Isa packed_for, int width) {
        const int isa = std::min(static_cast<int>(packed_for), static_cast<int>(active_isa()));
        if (isa >= static_cast<int>(Isa::Avx512) && width % 32 == 0) return gemm_kernel_avx512();
        if (isa >= static_cast<int>(Isa::Avx2)) return gemm_kernel_avx2();
        return gemm_kernel_portable();
    }
    static const float* conv_input(const DirectConvA& a) { return a.in; }
};

}  // namespace gemm_detail
}  // namespace exot
