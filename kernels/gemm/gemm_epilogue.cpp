#include "kernels/gemm/gemm_epilogue.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace exot {
namespace gemm_detail {

BlockEpilogue block_epilogue(const GemmEpilogue& ep, float alpha, float beta, bool first, bool last) {
    BlockEpilogue b;
    b.alpha = alpha;
    b.load_c = first ? beta != 0.f : true;
    b.beta = first ? beta : 1.f;
    if (first) b.bias = ep.bias;
    if (last) {
        b.post_scale = ep.post_scale;
        b.post_shift = ep.post_shift;
        b.relu = ep.relu;
    }
    if (residual_after_sum(ep) ? last : first) b.residual = ep.residual;
    b.ldr = ep.ldr;
    return b;
}

void epilogue_on_zero_product(int64_t M, int64_t N, float* C, int64_t ldc, float beta, const GemmEpilogue& ep) {
    for (int64_t m = 0; m < M; ++m) {
        float* c = C + m * ldc;
        for (int64_t n = 0; n < N; ++n) {
            float v = beta != 0.f ? beta * c[n] : 0.f;
            if (ep.bias) v += ep.bias[n];
            if (ep.post_scale) {
                v = v * ep.post_scale[n];
                v = v + ep.post_shift[n];
            }
            if (ep.residual) v += ep.residual[m * ep.ldr + n];
            if (ep.relu) v = std::max(v, 0.f);
            c[n] = v;
        }
    }
}

bool check_output_args(const char* what, int64_t M, int64_t N, const float* C, int64_t ldc, const GemmEpilogue& ep) {
    const std::string w(what);
    if (M < 0) throw std::invalid_argument(w + ": negative M");
    if (M == 0 || N == 0) return false;
    if (!C || ldc < N) throw std::invalid_argument(w + ": null C or ldc < N");
    if (ep.residual && ep.ldr < N) throw std::invalid_argument(w + ": residual ldr < N");
    if ((ep.post_scale == nullptr) != (ep.post_shift == nullptr))
        throw std::invalid_argument(w + ": post_scale and post_shift go together");
    return true;
}

}  // namespace gemm_detail
}  // namespace exot
