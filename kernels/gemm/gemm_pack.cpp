// fp32 weight packing: B in column panels of the width the active ISA's microkernel reads.
#include "kernels/gemm/gemm_pack.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

namespace exot {

PackedMatrix::PackedMatrix(int64_t k, int64_t n, Isa isa)
    : n_(n), k_(k), isa_(isa), width_(panel_width_for(isa)) {
    if (k < 0 || n < 0) throw std::invalid_argument("PackedMatrix: negative dimension");
    const size_t count = static_cast<size_t>(num_panels() * k_ * width_);
    data_ = aligned_alloc_floats(count);
    std::memset(data_.get(), 0, std::max<size_t>(count, 1) * sizeof(float));
}

namespace gemm_detail {

void pack_panels(float* dst, const float* src, int64_t K, int64_t N, int64_t ld, bool nk, int w,
                 int64_t panel_begin, int64_t panel_end) {
    for (int64_t j = panel_begin; j < panel_end; ++j) {
        float* p = dst + j * K * w;
        const int64_t n0 = j * w;
        const int64_t cols = std::min<int64_t>(w, N - n0);
        if (!nk) {
            for (int64_t k = 0; k < K; ++k) {
                std::memcpy(p + k * w, src + k * ld + n0, static_cast<size_t>(cols) * sizeof(float));
                for (int64_t c = cols; c < w; ++c) p[k * w + c] = 0.f;
            }
        } else {
            // Transposing copy in blocks of 8 k so the source rows are read in short runs.
            for (int64_t k0 = 0; k0 < K; k0 += 8) {
                const int64_t k1 = std::min<int64_t>(K, k0 + 8);
                for (int64_t c = 0; c < w; ++c) {
                    if (c < cols) {
                        const float* s = src + (n0 + c) * ld;
                        for (int64_t k = k0; k < k1; ++k) p[k * w + c] = s[k];
                    } else {
                        for (int64_t k = k0; k < k1; ++k) p[k * w + c] = 0.f;
                    }
                }
            }
        }
    }
}

void check_dims(const char* what, int64_t M, int64_t N, int64_t K) {
    if (M < 0 || N < 0 || K < 0)
        throw std::invalid_argument(std::string(what) + ": negative dimension");
}

}  // namespace gemm_detail

using gemm_detail::check_dims;
using gemm_detail::pack_panels;

PackedMatrix pack_weights(const float* w, int64_t N, int64_t K, int64_t ldw) {
    check_dims("pack_weights", 0, N, K);
    if (N > 0 && K > 0 && (w == nullptr || ldw < K))
        throw std::invalid_argument("pack_weights: null weights or ldw < K");
    // Serial on purpose: packing happens once at load, and callers may load layers from
    // inside their own pool tasks (the pool is not reentrant).
    PackedMatrix m(K, N, active_isa());
    if (!m.empty()) pack_panels(m.panel(0), w, K, N, ldw, true, m.panel_width(), 0, m.num_panels());
    return m;
}

PackedMatrix pack_weights_kn(const float* b, int64_t K, int64_t N, int64_t ldb) {
    check_dims("pack_weights_kn", 0, N, K);
    if (N > 0 && K > 0 && (b == nullptr || ldb < N))
        throw std::invalid_argument("pack_weights_kn: null matrix or ldb < N");
    PackedMatrix m(K, N, active_isa());
    if (!m.empty()) pack_panels(m.panel(0), b, K, N, ldb, false, m.panel_width(), 0, m.num_panels());
    return m;
}

}  // namespace exot
