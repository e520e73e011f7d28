// Entry points of the AVX2 and AVX-512 variants of the non-GEMM kernels (ops_avx2.cpp,
// ops_avx512.cpp, attention_avx2.cpp, attention_avx512.cpp). Internal: the dispatchers in
// kernels/*.cpp call these after checking exot::active_isa(); they do no threading themselves.
#pragma once

#include <cstddef>
#include <cstdint>

namespace exot {

// One attention call, shared by the scalar, AVX2 and AVX-512 bodies.
struct AttentionArgs {
    int64_t L = 0, S = 0;
    int heads = 0, head_dim = 0;
    const float* q = nullptr;
    int64_t ldq = 0;
    const float* k = nullptr;
    int64_t ldk = 0;
    const float* v = nullptr;
    int64_t ldv = 0;
    const float* key_bias = nullptr;   // S values: 0 for a key that takes part, -inf for a padded one
    float scale = 1.0f;
    // q is divided by this (= 1 / scale) rather than multiplied by scale: PyTorch computes
    // q / sqrt(head_dim), whose rounding differs from q * (1 / sqrt(head_dim)) in about 40% of
    // the elements (the two divisors are the same float for powers of two and 2^k * sqrt(2)).
    float q_divisor = 1.0f;
    float* out = nullptr;
    int64_t ldo = 0;
    // Per-head packed K and V for the tile path (see attention_simd.h): head h's block starts
    // at packed + h * attention_packed_head_floats(args).
    const float* packed = nullptr;
};

namespace x86 {

#define EXOT_DECLARE_OPS(ns)                                                                                  \
    namespace ns {                                                                                            \
    void exp_values(const float* x, float* out, int64_t n);                                                   \
    void add(const float* a, const float* b, float* out, int64_t n);                                          \
    void relu(const float* x, float* out, int64_t n);                                                         \
    void sigmoid(const float* x, float* out, int64_t n);                                                      \
    void scale_rows(int64_t rows, int64_t C, const float* x, const float* row_scale, float* out);            \
    void softmax_rows(int64_t rows, int64_t n, const float* x, float* out);                                   \
    void layer_norm_rows(int64_t rows, int64_t C, const float* x, const float* residual, const float* gamma, \
                         const float* beta, float eps, float* out);                                           \
    void max_pool_rows(const float* in, int H, int W, int C, int k, int stride, int pad, int OW, int oh_begin, \
                       int oh_end, float* out);                                                               \
    void avg_pool_channels(const float* in, int64_t pixels, int C, int c_begin, int c_end, float* out);       \
    /* Query rows per attention tile; scratch floats one worker needs. */                                    \
    int attention_tile_rows();                                                                                \
    size_t attention_scratch_floats(const AttentionArgs& a);                                                  \
    /* Packed K/V per head for the tile path, and the packing itself (one call per head). */               \
    size_t attention_packed_head_floats(const AttentionArgs& a);                                              \
    void attention_pack_head(const AttentionArgs& a, int head, float* dst);                                   \
    /* Rows [row0, min(row0 + attention_tile_rows(), L)) of one head; needs a.packed. */                     \
    void attention_tile(const AttentionArgs& a, int head, int64_t row0, float* scratch);                      \
    /* One query row of one head; cheaper than a tile when L is tiny (decoder cross-attention). */           \
    void attention_row(const AttentionArgs& a, int head, int64_t row, float* scratch);                        \
    }

EXOT_DECLARE_OPS(avx2)
EXOT_DECLARE_OPS(avx512)

#undef EXOT_DECLARE_OPS

}  // namespace x86
}  // namespace exot
