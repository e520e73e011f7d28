// AVX-VNNI int8 GEMM microkernel (the 256-bit, VEX-encoded vpdpbusd of CPUs with AVX2 and no
// AVX-512): a 6 x 16 tile of int32 sums (12 ymm accumulators, 2 for B, 1 broadcast) on the
// shared 256-bit tile (gemm_int8_tile_ymm.h). Built with -mavxvnni (this file only).
#include <immintrin.h>

#include "kernels/gemm/x86/gemm_int8_tile_ymm.h"
#include "kernels/gemm/x86/gemm_x86.h"

namespace exot {
namespace gemm_detail {
namespace {

struct AvxVnniOps {
    static constexpr int kMr = 6;
    static void dot(__m256i& acc, __m256i a, __m256i b) {
        __asm__("%{vex%} vpdpbusd %2, %1, %0" : "+x"(acc) : "x"(a), "x"(b));
    }
};

}  // namespace

Int8Kernel gemm_int8_kernel_avxvnni() { return Int8Kernel{AvxVnniOps::kMr, 16, &run_tile<AvxVnniOps>}; }

}  // namespace gemm_detail
}  // namespace exot
