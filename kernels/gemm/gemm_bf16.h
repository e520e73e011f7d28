// Reduced-precision GEMM: the B operand (weights) held as bfloat16, the A rows (activations)
// rounded to bfloat16 when a task stages them, products accumulated in fp32 by AVX512_BF16's
// vdpbf16ps, and the epilogue (bias, batch norm, residual, relu) in fp32.
//
// vdpbf16ps adds two products per fp32 lane: acc[n] += a[k] b[k][n] + a[k+1] b[k+1][n]. So B is
// packed in column panels of 32 with each pair of consecutive k interleaved per column, one
// 32-bit word per (k pair, column), and an A row is read as 32-bit words (k pairs) broadcast to
// all lanes. An odd K is padded with a zero row of B and a zero column of A.
//
// A PackedMatrix converted with convert_to_bf16 is dispatched here by gemm_packed* (gemm.h), so
// the layers that call them need no change. The products run in gemm.h's driver
// (gemm_driver.h) with the bf16 kernel traits (gemm_bf16_traits.h: each task converts its A
// rows to bf16 pairs; the AVX-512 tile is shared with fp32, x86/gemm_tile_avx512.h); packing
// and rounding are in gemm_bf16_pack.cpp. Without AVX512_BF16 at run time (the ISA limit
// lowered after loading) a portable kernel computes the same bf16 products in fp32, slowly.
#pragma once

#include <cstdint>
#include <vector>

#include "kernels/gemm/gemm.h"

namespace exot {

// bf16 weights in vdpbf16ps panels: panel j holds, for k pair p = 0..k_pairs-1 and column
// c = 0..31, the word (B[2p][32j + c], B[2p + 1][32j + c]) (low half = even k) at word p*32 + c;
// zero past K and N.
struct PackedBf16 {
    static constexpr int kWidth = 32;
    int64_t k = 0, n = 0, k_pairs = 0;
    AlignedPtr words;   // num_panels() * k_pairs * kWidth 32-bit words

    PackedBf16(int64_t k, int64_t n);   // zero-filled
    int64_t num_panels() const { return (n + kWidth - 1) / kWidth; }
    const uint32_t* panel(int64_t j) const { return reinterpret_cast<const uint32_t*>(words.get()) + j * k_pairs * kWidth; }
    uint32_t* panel(int64_t j) { return reinterpret_cast<uint32_t*>(words.get()) + j * k_pairs * kWidth; }
};

// Round to nearest even, as vcvtneps2bf16 does: subnormal inputs and results become zero (of the
// same sign), NaN stays a (quiet) NaN.
uint16_t bf16_from_float(float x);
float float_from_bf16(uint16_t h);
// x rounded to bf16 and back.
inline float bf16_round(float x) { return float_from_bf16(bf16_from_float(x)); }

// rows x K floats (row stride lds) -> bf16 (row stride ldd, in bf16 elements, even), each row
// padded with zeros to an even length. AVX-512 when available; bit-identical to bf16_from_float.
void bf16_convert_rows(const float* src, int64_t lds, int64_t rows, int64_t K, uint16_t* dst, int64_t ldd);

// The fp32 matrix B [K, N] (row-major) a PackedMatrix holds; throws for a bf16 one.
std::vector<float> unpack_kn(const PackedMatrix& m);

// Replaces the fp32 panels of m by bf16 ones (same K x N matrix, each value rounded).
void convert_to_bf16(PackedMatrix& m);
// As pack_weights / pack_weights_kn, straight to bf16.
PackedMatrix pack_weights_bf16(const float* w, int64_t N, int64_t K, int64_t ldw);
PackedMatrix pack_weights_kn_bf16(const float* b, int64_t K, int64_t N, int64_t ldb);

// The GEMMs of gemm.h on a bf16 B (called by gemm_packed* for converted matrices). The epilogue
// is gemm.h's, in fp32, except that k_block and k_first are ignored: the bf16 rounding of the
// operands is far larger than any difference between summation orders.
void gemm_bf16_packed(int64_t M, const float* A, int64_t lda, const PackedBf16& B, float* C, int64_t ldc,
                      const GemmEpilogue& ep, bool allow_threads = true);
void gemm_bf16_packed_rows(int64_t M, const GemmRowFill& fill, const PackedBf16& B, float* C, int64_t ldc,
                           const GemmEpilogue& ep);

// gemm_packed_direct_conv (gemm.h) on bf16 weights, reading a.in_bf16.
void gemm_bf16_direct_conv(const DirectConvA& a, const PackedBf16& B, float* C, int64_t ldc, const GemmEpilogue& ep);

// gemm_residual_may_be_output (gemm.h) for bf16 weights (ldr == ldc checked by the caller).
bool gemm_bf16_residual_may_be_output(const PackedBf16& B, const GemmEpilogue& ep);

// Test reference: A and B rounded to bf16 (bf16_round), the products summed in double, then the
// epilogue in the documented order. B given as [K, N] (row stride ldb), already in fp32.
void gemm_bf16_reference(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
                         float* C, int64_t ldc, const GemmEpilogue& ep);

}  // namespace exot
