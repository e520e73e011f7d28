// int8 GEMM: weights (B) quantised once, symmetric per output column (scale = max |column| /
// qmax); activations (A) quantised per row as the GEMM stages them, once per product (dynamic,
// asymmetric: the row's range [min(0, min x), max(0, max x)] mapped onto the uint8 codes 0..255, x = scale *
// (code - zero point)); products summed exactly in int32, and dequantised in the kernel's store
// (the accumulator, less the row's zero point times B's column sum, times the row and column
// scales) before the fp32 epilogue (bias, batch norm, residual, relu).
//
// Why dynamic per-row activation scales: they need no calibration frames and no extra step
// from the user, they follow each token's (and each pixel patch's) own range, so one outlier
// row costs no resolution elsewhere, and they are computed in the pass that converts the rows
// anyway (a min and a max per row). Why asymmetric: most inputs follow a relu, and a symmetric
// code would leave half of the 256 codes unused there (measured on the seeded ST50's bottleneck
// feature against fp32: 3.3% relative L2 with symmetric codes, 2.7% with these).
//
// Layout (vpdpbusd): B in column panels of `width` (32 for the AVX-512 VNNI kernel, 16 for the
// 256-bit ones and the portable kernel), one 32-bit word per (k quad, column) holding that
// column's 4 consecutive k (lowest byte = lowest k); K padded to a multiple of 4 with zeros.
// An A word is 4 consecutive k of a row, broadcast to all lanes.
//
// Kernels, chosen at run time by active_isa_level() and the level the weights were packed for:
//   avx512   AVX512_VNNI vpdpbusd zmm, 14 x 32 (x86/gemm_int8_avx512.cpp)
//   avxvnni  AVX-VNNI {vex} vpdpbusd ymm, 6 x 16 (x86/gemm_int8_avxvnni.cpp)
//   avx2     vpmaddubsw + vpmaddwd, 4 x 16 (x86/gemm_int8_avx2.cpp). vpmaddubsw saturates its
//            int16 pair sums, so weights packed for this level keep 7 bits (qmax 64: 2 * 255 *
//            64 = 32640 fits) and its sums are exact too.
//   scalar   the portable kernel (gemm_portable_kernels.cpp), the same integer sums in C++.
// A matrix packed for another level stays usable: a level whose kernel cannot take it (the
// AVX2 kernel and 8-bit weights, the AVX-512 kernel and 16-wide panels) runs the portable one.
#pragma once

#include <cstdint>
#include <vector>

#include "engine/cpu_features.h"
#include "kernels/gemm/gemm.h"

namespace exot {

struct PackedInt8 {
    int64_t k = 0, n = 0, k_quads = 0;
    int width = 16;
    Isa level = Isa::Scalar;   // the kernel level the panels and qmax were chosen for
    int qmax = 127;            // weights in [-qmax, qmax]
    AlignedPtr words;          // num_panels() * k_quads * width 32-bit words
    std::vector<float> scale;  // [num_panels() * width], zero past n
    std::vector<int32_t> sum;  // [num_panels() * width]: sum_k q[k][n] (for A's zero points)

    PackedInt8(int64_t k, int64_t n, Isa level);   // zero-filled
    int64_t num_panels() const { return (n + width - 1) / width; }
    const uint32_t* panel(int64_t j) const { return reinterpret_cast<const uint32_t*>(words.get()) + j * k_quads * width; }
    uint32_t* panel(int64_t j) { return reinterpret_cast<uint32_t*>(words.get()) + j * k_quads * width; }
    // The quantised weight B[k][n] (for references and tests).
    int8_t q(int64_t kk, int64_t nn) const;
};

// The level the int8 kernels run at now: active_isa_level(), except that the AVX-512 level
// without AVX512_VNNI has no int8 kernel (Isa::Scalar is returned then; require_precision
// refuses that case before any weights are converted).
Isa int8_kernel_level();
// Panel width and weight range for weights packed at a level.
int int8_panel_width(Isa level);
int int8_weight_qmax(Isa level);

// Row quantisation as the GEMM stages A: per row lo = min(0, min x), hi = max(0, max x),
// inv = 255 / (hi - lo), zero point z = round_to_even(-lo * inv), code = clamp(round_to_even(x *
// inv) + z, 0, 255), K padded with z (a zero) to a multiple of 4; scales[r] = (hi - lo) / 255,
// zeros[r] = z (scale 0 for an all-zero row; NaN for a row with a non-finite value, whose codes
// are then 0). ldd in bytes, a multiple of 4. SIMD when AVX2 is active; the same bytes as the
// plain loop.
void int8_quantize_rows(const float* src, int64_t lds, int64_t rows, int64_t K, uint8_t* dst, int64_t ldd,
                        float* scales, int32_t* zeros);

// One code for a whole tensor (a direct convolution's input, whose kernel taps must share a
// scale): the rule of int8_quantize_rows over all n values at once. int8_quantize_with codes
// values with a given code (clamped to 0..255); a NaN scale (a non-finite value) codes all as 0.
struct Int8Code {
    float scale = 0.f;   // (hi - lo) / 255; 0 for an all-zero tensor, NaN for a non-finite one
    float inv = 0.f;     // 255 / (hi - lo), what the codes are computed with
    int32_t zero = 0;
};
Int8Code int8_tensor_code(const float* x, int64_t n);
void int8_quantize_with(const Int8Code& code, const float* src, int64_t n, uint8_t* dst);

// B [K, N] (row stride ldb) quantised per column and packed for the current int8_kernel_level().
PackedMatrix pack_weights_kn_int8(const float* b, int64_t K, int64_t N, int64_t ldb);
// B[k][n] = b[k * ld_k + n * ld_n], quantised and packed as pack_weights_kn_int8 into p (which
// keeps its storage when its shape and level already match); a column with a non-finite value
// gets codes 0 and scale NaN (its products come out NaN). For operands made at run time:
// attention packs each head's K (ld_k = 1) and V (ld_n = 1) this way once per call.
void pack_int8_strided(const float* b, int64_t K, int64_t N, int64_t ld_k, int64_t ld_n, PackedInt8& p);
// w [N, K] (a PyTorch Linear weight), as pack_weights.
PackedMatrix pack_weights_int8(const float* w, int64_t N, int64_t K, int64_t ldw);
// Replaces the fp32 panels of m by int8 ones (same matrix; a bf16 matrix is refused).
void convert_to_int8(PackedMatrix& m);

// The GEMMs of gemm.h on an int8 B (called by gemm_packed* for converted matrices). The epilogue
// is gemm.h's, in fp32; k_block and k_first are ignored (the sums are exact integers).
void gemm_int8_packed(int64_t M, const float* A, int64_t lda, const PackedInt8& B, float* C, int64_t ldc,
                      const GemmEpilogue& ep, bool allow_threads = true);
void gemm_int8_packed_rows(int64_t M, const GemmRowFill& fill, const PackedInt8& B, float* C, int64_t ldc,
                           const GemmEpilogue& ep);
// gemm_int8_packed on rows the caller has coded already: row m's K codes (then zero points up
// to whole quads) at codes + m * 4 * ld_words, x = row_scales[m] * (code - row_zeros[m]).
// ld_words >= B's k quads; int8_coded_row_words(K) is the stride the GEMM itself stages with.
void gemm_int8_packed_coded(int64_t M, const uint8_t* codes, int64_t ld_words, const float* row_scales,
                            const int32_t* row_zeros, const PackedInt8& B, float* C, int64_t ldc, const GemmEpilogue& ep,
                            bool allow_threads = true);
int64_t int8_coded_row_words(int64_t K);
bool gemm_int8_residual_may_be_output(const PackedInt8& B, const GemmEpilogue& ep);
// A direct convolution (gemm.h's DirectConvA) on the uint8 codes of its padded input (in_u8,
// in_scale, in_zero): K segments of whole quads, read in place.
void gemm_int8_direct_conv(const DirectConvA& a, const PackedInt8& B, float* C, int64_t ldc, const GemmEpilogue& ep);

// Test reference: A quantised by int8_quantize_rows, B's quantised values and scales from the
// packed matrix, integer sums, the kernels' dequantisation formula, then the epilogue in the
// documented order (a single K block).
void gemm_int8_reference(int64_t M, const float* A, int64_t lda, const PackedInt8& B, float* C, int64_t ldc,
                         const GemmEpilogue& ep);

}  // namespace exot
