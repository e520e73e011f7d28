// AVX2 + FMA GEMM microkernel: a 6 x 16 register tile (12 ymm accumulators, 2 for the B row,
// 1 broadcast). Panels wider than 16 (packed for AVX-512) are run as 16-column slices.
#include <immintrin.h>

#include "kernels/gemm/gemm_store_generic.h"
#include "kernels/gemm/x86/gemm_x86.h"

namespace exot {
namespace gemm_detail {
namespace {

constexpr int kMr = 6;

// acc holds the tile as [R][16]; full-width tiles take the vector path.
template <int R>
inline void epilogue(const float* acc, const GemmTile& t) {
    if (t.nr < 16) {
        store_tile_generic(acc, 16, t);
        return;
    }
    const __m256 alpha = _mm256_set1_ps(t.alpha);
    const __m256 beta = _mm256_set1_ps(t.beta);
    const __m256 zero = _mm256_setzero_ps();
    __m256 bias0 = zero, bias1 = zero, sc0 = zero, sc1 = zero, sh0 = zero, sh1 = zero;
    if (t.bias) {
        bias0 = _mm256_loadu_ps(t.bias);
        bias1 = _mm256_loadu_ps(t.bias + 8);
    }
    if (t.post_scale) {
        sc0 = _mm256_loadu_ps(t.post_scale);
        sc1 = _mm256_loadu_ps(t.post_scale + 8);
        sh0 = _mm256_loadu_ps(t.post_shift);
        sh1 = _mm256_loadu_ps(t.post_shift + 8);
    }
    for (int r = 0; r < R; ++r) {
        float* c = t.c + r * t.ldc;
        __m256 v0 = _mm256_load_ps(acc + r * 16);
        __m256 v1 = _mm256_load_ps(acc + r * 16 + 8);
        if (t.alpha != 1.f) {
            v0 = _mm256_mul_ps(alpha, v0);
            v1 = _mm256_mul_ps(alpha, v1);
        }
        if (t.load_c) {
            v0 = _mm256_fmadd_ps(beta, _mm256_loadu_ps(c), v0);
            v1 = _mm256_fmadd_ps(beta, _mm256_loadu_ps(c + 8), v1);
        }
        if (t.bias) {
            v0 = _mm256_add_ps(v0, bias0);
            v1 = _mm256_add_ps(v1, bias1);
        }
        if (t.post_scale) {
            v0 = _mm256_mul_ps(v0, sc0);
            v1 = _mm256_mul_ps(v1, sc1);
            __asm__("" : "+x"(v0), "+x"(v1));   // no fused multiply-add across this point
            v0 = _mm256_add_ps(v0, sh0);
            v1 = _mm256_add_ps(v1, sh1);
        }
        if (t.residual) {
            const float* res = t.residual + r * t.ldr;
            v0 = _mm256_add_ps(v0, _mm256_loadu_ps(res));
            v1 = _mm256_add_ps(v1, _mm256_loadu_ps(res + 8));
        }
        if (t.relu) {
            v0 = _mm256_max_ps(v0, zero);
            v1 = _mm256_max_ps(v1, zero);
        }
        _mm256_storeu_ps(c, v0);
        _mm256_storeu_ps(c + 8, v1);
    }
}

// One 16-column slice; t.nr <= 16 here.
template <int R>
void tile16(const GemmTile& t) {
    // Every loop over r is fully unrolled so the accumulators live in registers.
    __m256 c0[R], c1[R];
#pragma GCC unroll 6
    for (int r = 0; r < R; ++r) c0[r] = c1[r] = _mm256_setzero_ps();
    const int64_t lda = t.lda;
    const float* b = t.b;
    const int64_t bs = t.b_stride;
    // One segment of all of K, or the segments of GemmTile::a_seg.
    const int64_t segs = t.a_seg ? t.kc / t.a_seg_len : 1;
    const int64_t seg_len = t.a_seg ? t.a_seg_len : t.kc;
    for (int64_t s = 0; s < segs; ++s) {
        const float* a = t.a_seg ? t.a + t.a_seg[s] : t.a;
        for (int64_t k = 0; k < seg_len; ++k) {
            const __m256 b0 = _mm256_load_ps(b);
            const __m256 b1 = _mm256_load_ps(b + 8);
#pragma GCC unroll 6
            for (int r = 0; r < R; ++r) {
                const __m256 av = _mm256_broadcast_ss(a + r * lda);
                c0[r] = _mm256_fmadd_ps(av, b0, c0[r]);
                c1[r] = _mm256_fmadd_ps(av, b1, c1[r]);
            }
            a += 1;
            b += bs;
        }
    }
    alignas(32) float acc[R * 16];
#pragma GCC unroll 6
    for (int r = 0; r < R; ++r) {
        _mm256_store_ps(acc + r * 16, c0[r]);
        _mm256_store_ps(acc + r * 16 + 8, c1[r]);
    }
    epilogue<R>(acc, t);
}

template <int R>
void tile(const GemmTile& t) {
    // Panels packed wider than 16 are processed slice by slice.
    GemmTile s = t;
    for (int j0 = 0; j0 < t.nr; j0 += 16) {
        s.b = t.b + j0;
        s.c = t.c + j0;
        s.nr = t.nr - j0 < 16 ? t.nr - j0 : 16;
        s.bias = t.bias ? t.bias + j0 : nullptr;
        s.post_scale = t.post_scale ? t.post_scale + j0 : nullptr;
        s.post_shift = t.post_shift ? t.post_shift + j0 : nullptr;
        s.residual = t.residual ? t.residual + j0 : nullptr;
        tile16<R>(s);
    }
}

void run_tile(const GemmTile& t) {
    switch (t.mr) {
        case 1: tile<1>(t); break;
        case 2: tile<2>(t); break;
        case 3: tile<3>(t); break;
        case 4: tile<4>(t); break;
        case 5: tile<5>(t); break;
        case 6: tile<6>(t); break;
        default: break;
    }
}

}  // namespace

GemmKernel gemm_kernel_avx2() { return GemmKernel{kMr, 16, &run_tile}; }

}  // namespace gemm_detail
}  // namespace exot
