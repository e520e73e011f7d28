// fp32 panel packing shared by pack_weights* and the general gemm, which packs B per call.
#pragma once

#include <cstdint>

#include "kernels/gemm/gemm.h"

namespace exot {
namespace gemm_detail {

// dst gets panels of width w: dst[j*K*w + k*w + (n - j*w)] = B(k, n), zero past N.
// B(k, n) = src[k*ld + n] (kn) or src[n*ld + k] (nk).
void pack_panels(float* dst, const float* src, int64_t K, int64_t N, int64_t ld, bool nk, int w,
                 int64_t panel_begin, int64_t panel_end);

// Throws std::invalid_argument when a dimension is negative.
void check_dims(const char* what, int64_t M, int64_t N, int64_t K);

}  // namespace gemm_detail
}  // namespace exot
