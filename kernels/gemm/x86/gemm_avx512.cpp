// AVX-512 fp32 GEMM microkernel on the shared 14 x 32 tile (gemm_tile_avx512.h). Per k step:
// 2 aligned B loads, 14 broadcasts, 28 FMAs.
// GCC 12 reports its own _mm512_undefined_ps() inside the intrinsics as uninitialised.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"

#include <immintrin.h>

#include "kernels/gemm/x86/gemm_tile_avx512.h"
#include "kernels/gemm/x86/gemm_x86.h"

namespace exot {
namespace gemm_detail {
namespace {

struct Fp32Ops {
    using Tile = GemmTile;
    using AWord = float;
    using BVec = __m512;
    static constexpr int kKPerWord = 1;
    static constexpr bool kFusedAffine = false;   // a batch norm rounds its product, as PyTorch does
    static constexpr int kShortChains1 = 4, kShortChains2 = 2, kShortChains3 = 2;

    static __m512 load_b(const float* b) { return _mm512_load_ps(b); }
    static __m512 broadcast(const float* a) { return _mm512_set1_ps(*a); }
    static __m512 madd(__m512 acc, __m512 a, __m512 b) { return _mm512_fmadd_ps(a, b, acc); }

    // n steps of k from a (broadcasts straight from the rows of A) and b, one FMA chain per output.
    template <int R>
    static void accumulate(const float* a, int64_t lda, const float*& b, int64_t n, __m512 (&c0)[R],
                           __m512 (&c1)[R]) {
        for (int64_t k = 0; k < n; ++k) {
            const __m512 b0 = _mm512_load_ps(b);
            const __m512 b1 = _mm512_load_ps(b + 16);
#pragma GCC unroll 14
            for (int r = 0; r < R; ++r) {
                const __m512 av = _mm512_set1_ps(a[r * lda]);
                c0[r] = _mm512_fmadd_ps(av, b0, c0[r]);
                c1[r] = _mm512_fmadd_ps(av, b1, c1[r]);
            }
            a += 1;
            b += kPanel;
        }
    }
};

}  // namespace

GemmKernel gemm_kernel_avx512() { return GemmKernel{kMr, kPanel, &run_tile<Fp32Ops>}; }

}  // namespace gemm_detail
}  // namespace exot
