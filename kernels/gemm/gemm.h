// Single-precision GEMM: weights packed once into panels for the active ISA's microkernel,
// activations multiplied against them with a fused epilogue (bias, residual, relu).
//
// One driver serves every element type (gemm_driver.h: blocking, the task grid over the global
// pool, the staging of A, K blocks), a template over kernel traits: fp32 here
// (gemm_fp32_traits.h), bf16 in gemm_bf16.h, int8 in gemm_int8.h. Around it:
//   gemm_epilogue.h        how the epilogue below is spread over the K blocks (written once)
//   gemm_tile.h            the tile interface of the microkernels
//   gemm_pack.cpp          fp32 packing; gemm_bf16_pack.cpp, gemm_int8_pack.cpp the others
//   gemm_portable_kernels  the plain C++ microkernels; x86/ the AVX2 and AVX-512 ones
// The output is cut into (M-block x N-block) tasks; inside a task K is cut into blocks of about
// 256 so one B panel slice (kc x 32) stays in L1 while the register tiles of A stream past it
// from L2. The register tile is 14x32 on AVX-512, 6x16 on AVX2 and 4x16 in the portable kernel.
// A is read in place (broadcasts from its rows), except for row strides that alias in L1, which
// are copied per block.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>

#include "engine/cpu_features.h"
#include "engine/tensor.h"

namespace exot {

struct PackedBf16;   // kernels/gemm/gemm_bf16.h
struct PackedInt8;   // kernels/gemm/gemm_int8.h

// Applied to the product in this order: + bias[n], + residual[m*ldr + n], relu (with
// post_scale: + bias, * post_scale, + post_shift, + residual, relu). The bias joins the first
// K block's sum, and so does the residual unless post_scale or residual_after_sum is set.
struct GemmEpilogue {
    const float* bias = nullptr;      // [N] or null
    const float* residual = nullptr;  // [M, ldr] or null; may be C itself (same pointer, ldr == ldc) unless post_scale or residual_after_sum
    int64_t ldr = 0;
    bool relu = false;
    // > 0: K is summed in consecutive blocks of exactly this many products (the last one
    // shorter), each block from zero and then added to the running sum, with bias and residual
    // joining the first block. This fixes the rounding to that of a reference implementation
    // with the same blocking (PyTorch's oneDNN convolutions, see conv2d.h); 0 lets the driver
    // choose its own K blocks for speed.
    int64_t k_block = 0;
    // With k_block: the first block's length when it differs (> 0), e.g. one longer when A's
    // first column is all ones and B's first row the bias, so that the bias starts the sum.
    int64_t k_first = 0;
    // [N] each or null (both or neither): after the whole sum and the bias, v = v * post_scale[n],
    // then + post_shift[n], each rounded on its own (a batch norm applied after the convolution,
    // as PyTorch does); residual and relu then follow this instead of joining the first block.
    const float* post_scale = nullptr;
    const float* post_shift = nullptr;
    // The residual (and relu) after the whole sum and bias rather than with the first K block:
    // PyTorch's x + linear(x) rounds the finished product before adding x.
    bool residual_after_sum = false;
};

// The B operand (K x N) packed into column panels of panel_width() floats: panel j holds
// B[k][j*w .. j*w + w) for k = 0..K-1 contiguously, zero-padded past N. The width follows the
// microkernel of the ISA active at pack time (32 for AVX-512, 16 otherwise); any kernel of a
// lower ISA can consume a wider panel, so the matrix stays usable if the ISA limit drops.
class PackedMatrix {
public:
    PackedMatrix() = default;
    PackedMatrix(int64_t k, int64_t n, Isa isa);   // storage allocated, contents zero
    PackedMatrix(PackedMatrix&&) noexcept = default;
    PackedMatrix& operator=(PackedMatrix&&) noexcept = default;
    PackedMatrix(const PackedMatrix&) = delete;
    PackedMatrix& operator=(const PackedMatrix&) = delete;

    int64_t n() const { return n_; }
    int64_t k() const { return k_; }
    Isa isa() const { return isa_; }
    bool empty() const { return n_ == 0 || k_ == 0; }
    int panel_width() const { return width_; }
    int64_t num_panels() const { return (n_ + width_ - 1) / width_; }
    const float* panel(int64_t j) const { return data_.get() + j * k_ * width_; }
    float* panel(int64_t j) { return data_.get() + j * k_ * width_; }

    static int panel_width_for(Isa isa) { return isa == Isa::Avx512 ? 32 : 16; }

    // Non-null once the matrix is held in bf16 instead (convert_to_bf16, kernels/gemm/gemm_bf16.h):
    // the fp32 panels are then gone and gemm_packed* run the bf16 kernels.
    const PackedBf16* bf16() const { return bf16_.get(); }
    void set_bf16(std::shared_ptr<const PackedBf16> b) {
        bf16_ = std::move(b);
        if (bf16_) data_.reset();
    }
    // The same for int8 weights (convert_to_int8, kernels/gemm/gemm_int8.h).
    const PackedInt8* int8() const { return int8_.get(); }
    void set_int8(std::shared_ptr<const PackedInt8> q) {
        int8_ = std::move(q);
        if (int8_) data_.reset();
    }

private:
    AlignedPtr data_;
    std::shared_ptr<const PackedBf16> bf16_;
    std::shared_ptr<const PackedInt8> int8_;
    int64_t n_ = 0, k_ = 0;
    Isa isa_ = Isa::Scalar;
    int width_ = 16;
};

// w is [N, K] row-major with row stride ldw (PyTorch Linear weight [out, in], or a conv weight
// reshaped to [out, kh*kw*in]); the packed matrix represents B = w^T (K x N).
PackedMatrix pack_weights(const float* w, int64_t N, int64_t K, int64_t ldw);
// Same, but the argument is B itself, [K, N] row-major with row stride ldb.
PackedMatrix pack_weights_kn(const float* b, int64_t K, int64_t N, int64_t ldb);

// C[M,N] (row stride ldc) = A[M,K] (row stride lda) * B, then the epilogue.
// Threads over current_pool(): the output is split into tiles (over N when M is small).
// (A graph calls these through a GemmKernelSet, kernels/conv/gemm_kernel_set.h.)
void gemm_packed(int64_t M, const float* A, int64_t lda, const PackedMatrix& B, float* C, int64_t ldc,
                 const GemmEpilogue& ep = {});

// Implicit GEMM: the rows of A are generated on demand instead of being read from memory
// (im2col fused into the product, so the column matrix never leaves the cache). fill(m0, rows,
// dst, ld) writes rows [m0, m0 + rows) of the M x K matrix A, all K columns, to dst with row
// stride ld. It runs on the pool's threads, concurrently for disjoint rows, so it must not use
// the pool itself. Each row is generated once per N block (usually exactly once).
using GemmRowFill = std::function<void(int64_t m0, int64_t rows, float* dst, int64_t ld)>;
void gemm_packed_rows(int64_t M, const GemmRowFill& fill, const PackedMatrix& B, float* C, int64_t ldc,
                      const GemmEpilogue& ep = {});

// Direct convolution (no im2col): the rows of A are the output pixels of a kh x kw convolution
// read straight from its zero-padded input. Row (oy, ox), column k is
//   in[(oy * stride * Wp + ox * stride) * cin + seg_offsets[k / seg_len] + k % seg_len],
// i.e. K is a sequence of segments of seg_len contiguous input channels, each at the offset
// of its kernel tap and channel group, in the packed weights' K order. Output pixel (oy, ox)
// is row oy * Wo + ox of C. K blocks (chosen, or fixed by ep.k_block) are whole segments.
struct DirectConvA {
    const float* in = nullptr;   // padded input [Hp, Wp, cin]
    const uint16_t* in_bf16 = nullptr;   // the same in bf16, read instead for bf16 weights
    // The same as uint8 codes for int8 weights, one scale and zero point for the whole input
    // (x = in_scale * (code - in_zero); the border holds in_zero), so that every kernel tap of
    // an output pixel shares its row's scale (int8_tensor_code in gemm_int8.h).
    const uint8_t* in_u8 = nullptr;
    float in_scale = 0.f;
    int32_t in_zero = 0;
    int Ho = 0, Wo = 0, Wp = 0, stride = 1, cin = 0;
    const int64_t* seg_offsets = nullptr;   // [K / seg_len]
    int64_t seg_len = 0;

    // The GEMM drivers' M tiles: each output row on its own (a tile's pixels must be equally
    // spaced in the input), cut into tiles_per_row(mr) tiles of equal size (a 20-pixel row is
    // two tiles of 10, not 14 + 6). Tile i holds `rows` pixels from output row `first` of C;
    // its first pixel's kernel window starts `in_offset` elements into the padded input.
    struct Tile {
        int64_t first, rows, in_offset;
    };
    int64_t tiles_per_row(int mr) const { return (Wo + mr - 1) / mr; }
    Tile tile(int64_t i, int mr) const {
        const int64_t tpr = tiles_per_row(mr), oy = i / tpr, q = i % tpr;
        const int64_t x0 = Wo * q / tpr, x1 = Wo * (q + 1) / tpr;
        return Tile{oy * Wo + x0, x1 - x0, (oy * stride * Wp + x0 * stride) * cin};
    }
};
void gemm_packed_direct_conv(const DirectConvA& a, const PackedMatrix& B, float* C, int64_t ldc,
                             const GemmEpilogue& ep = {});

// Whether ep.residual may be C itself (updated in place) for a product with these weights:
// the residual has to be read in the store that first overwrites C, so it must join the first
// K block (no post_scale / residual_after_sum) or K must be summed in one block; and ldr == ldc.
bool gemm_residual_may_be_output(const PackedMatrix& B, const GemmEpilogue& ep, int64_t ldc);

// General GEMM on unpacked operands: C = alpha * A * op(B) + beta * C, where op(B) = B stored
// [K, N] (row stride ldb), or B^T when trans_b (B stored [N, K], row stride ldb). B is packed
// on the fly. With beta == 0, C is not read (it may hold garbage or NaN).
void gemm(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
          bool trans_b, float* C, int64_t ldc, float alpha = 1.f, float beta = 0.f);

// The same two operations on the calling thread only, for callers that already run inside a
// current_pool() task (the pool is not reentrant).
void gemm_packed_serial(int64_t M, const float* A, int64_t lda, const PackedMatrix& B, float* C,
                        int64_t ldc, const GemmEpilogue& ep = {});
void gemm_serial(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B,
                 int64_t ldb, bool trans_b, float* C, int64_t ldc, float alpha = 1.f, float beta = 0.f);

// Plain triple loop with double accumulation: the test reference.
void gemm_reference(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B,
                    int64_t ldb, bool trans_b, float* C, int64_t ldc, float alpha = 1.f, float beta = 0.f);

}  // namespace exot
