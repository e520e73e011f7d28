// AVX512_BF16 GEMM microkernel on the shared 14 x 32 tile (gemm_tile_avx512.h). Per k pair:
// 2 aligned B loads, 14 broadcasts, 28 vdpbf16ps (two multiply-adds per lane each). Also the
// fp32 -> bf16 row conversion.
// GCC 12 reports its own _mm512_undefined_ps() inside the intrinsics as uninitialised.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"

#include <immintrin.h>

#include "kernels/gemm/x86/gemm_tile_avx512.h"
#include "kernels/gemm/x86/gemm_x86.h"

namespace exot {
namespace gemm_detail {
namespace {

inline __m512bh as_bh(__m512i v) { return (__m512bh)v; }   // same 64 bytes, other element type

// Row r of the tile from four base pointers (rows 0, 4, 7, 11) and the strides l and 3l, so
// every broadcast is one addressing mode (base + index * scale) and the 14 row addresses need
// 6 registers instead of 14 (which spilled to the stack).
inline const Bf16Pair* row_ptr(int r, const Bf16Pair* a0, const Bf16Pair* a4, const Bf16Pair* a7,
                               const Bf16Pair* a11, int64_t l, int64_t l3) {
    switch (r) {
        case 0: return a0;
        case 1: return a0 + l;
        case 2: return a0 + 2 * l;
        case 3: return a0 + l3;
        case 4: return a4;
        case 5: return a4 + l;
        case 6: return a4 + 2 * l;
        case 7: return a7;
        case 8: return a7 + l;
        case 9: return a7 + 2 * l;
        case 10: return a7 + l3;
        case 11: return a11;
        case 12: return a11 + l;
        default: return a11 + 2 * l;
    }
}

// n k pairs from the rows at a (stride l words) against b, into the accumulators.
template <int R>
inline void accumulate_rows(const Bf16Pair* a, int64_t l, const uint32_t*& b, int64_t n, __m512 (&c0)[R], __m512 (&c1)[R]) {
    const int64_t l3 = 3 * l;
    // Bases of rows past R are never read (row_ptr folds away for them).
    const Bf16Pair* a0 = a;
    const Bf16Pair* a4 = a + (R > 4 ? 4 * l : 0);
    const Bf16Pair* a7 = a + (R > 7 ? 7 * l : 0);
    const Bf16Pair* a11 = a + (R > 11 ? 11 * l : 0);
    for (int64_t p = 0; p < n; ++p) {
        const __m512bh b0 = as_bh(_mm512_load_si512(b));
        const __m512bh b1 = as_bh(_mm512_load_si512(b + 16));
#pragma GCC unroll 14
        for (int r = 0; r < R; ++r) {
            const __m512bh av = as_bh(_mm512_set1_epi32(static_cast<int>(*row_ptr(r, a0, a4, a7, a11, l, l3))));
            c0[r] = _mm512_dpbf16_ps(c0[r], av, b0);
            c1[r] = _mm512_dpbf16_ps(c1[r], av, b1);
        }
        ++a0;
        ++a4;
        ++a7;
        ++a11;
        b += kPanel;
    }
}

struct Bf16Ops {
    using Tile = Bf16Tile;
    using AWord = uint32_t;   // read through Bf16Pair (it may alias the staged bf16 elements)
    using BVec = __m512bh;
    static constexpr int kKPerWord = 2;
    static constexpr bool kFusedAffine = true;
    static constexpr int kShortChains1 = 8, kShortChains2 = 4, kShortChains3 = 2;

    static __m512bh load_b(const uint32_t* b) { return as_bh(_mm512_load_si512(b)); }
    static __m512bh broadcast(const uint32_t* a) {
        return as_bh(_mm512_set1_epi32(static_cast<int>(*reinterpret_cast<const Bf16Pair*>(a))));
    }
    static __m512 madd(__m512 acc, __m512bh a, __m512bh b) { return _mm512_dpbf16_ps(acc, a, b); }

    template <int R>
    static void accumulate(const uint32_t* a, int64_t lda, const uint32_t*& b, int64_t n, __m512 (&c0)[R],
                           __m512 (&c1)[R]) {
        accumulate_rows<R>(reinterpret_cast<const Bf16Pair*>(a), lda, b, n, c0, c1);
    }
};

}  // namespace

Bf16Kernel gemm_bf16_kernel_avx512() { return Bf16Kernel{kMr, kPanel, &run_tile<Bf16Ops>}; }

void bf16_convert_rows_avx512(const float* src, int64_t lds, int64_t rows, int64_t K, uint16_t* dst, int64_t ldd) {
    const int64_t padded = (K + 1) / 2 * 2;
    for (int64_t r = 0; r < rows; ++r) {
        const float* s = src + r * lds;
        uint16_t* d = dst + r * ldd;
        int64_t k = 0;
        for (; k + 32 <= K; k += 32) {
            const __m512bh v = _mm512_cvtne2ps_pbh(_mm512_loadu_ps(s + k + 16), _mm512_loadu_ps(s + k));
            _mm512_storeu_si512(d + k, (__m512i)v);
        }
        if (k < padded) {
            // Lanes past K load as zero, which also writes the padding column of an odd K.
            const int64_t left = K - k;
            const __mmask16 lo = left >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << left) - 1u);
            const __mmask16 hi = left <= 16 ? __mmask16(0) : __mmask16((1u << (left - 16)) - 1u);
            const __m512bh v = _mm512_cvtne2ps_pbh(_mm512_maskz_loadu_ps(hi, s + k + 16), _mm512_maskz_loadu_ps(lo, s + k));
            const int64_t out = padded - k;
            const __mmask32 m = out >= 32 ? __mmask32(0xFFFFFFFFu) : __mmask32((1u << out) - 1u);
            _mm512_mask_storeu_epi16(d + k, m, (__m512i)v);
        }
    }
}

}  // namespace gemm_detail
}  // namespace exot
