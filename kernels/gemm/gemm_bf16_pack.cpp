// bf16 rounding and weight packing: B in vdpbf16ps panels of k pairs (gemm_bf16.h).
#include "kernels/gemm/gemm_bf16.h"

#include <algorithm>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <vector>

#include "kernels/gemm/x86/gemm_x86.h"

namespace exot {

// ---------------------------------------------------------------------------------------------
// Rounding

uint16_t bf16_from_float(float x) {
    uint32_t u;
    std::memcpy(&u, &x, sizeof u);
    const uint32_t sign = u & 0x80000000u;
    const uint32_t exp = u & 0x7F800000u;
    if (exp == 0x7F800000u && (u & 0x007FFFFFu)) return static_cast<uint16_t>((u >> 16) | 0x0040u);  // quiet NaN
    if (exp == 0) return static_cast<uint16_t>(sign >> 16);   // zero and subnormals
    u += 0x7FFFu + ((u >> 16) & 1u);                           // to nearest, ties to even (may reach inf)
    return static_cast<uint16_t>(u >> 16);
}

float float_from_bf16(uint16_t h) {
    const uint32_t u = static_cast<uint32_t>(h) << 16;
    float x;
    std::memcpy(&x, &u, sizeof x);
    return x;
}

void bf16_convert_rows(const float* src, int64_t lds, int64_t rows, int64_t K, uint16_t* dst, int64_t ldd) {
    if (bf16_available()) return gemm_detail::bf16_convert_rows_avx512(src, lds, rows, K, dst, ldd);
    for (int64_t r = 0; r < rows; ++r) {
        for (int64_t k = 0; k < K; ++k) dst[r * ldd + k] = bf16_from_float(src[r * lds + k]);
        if (K % 2) dst[r * ldd + K] = 0;
    }
}

// ---------------------------------------------------------------------------------------------
// Packing

PackedBf16::PackedBf16(int64_t k_, int64_t n_) : k(k_), n(n_), k_pairs((k_ + 1) / 2) {
    if (k_ < 0 || n_ < 0) throw std::invalid_argument("PackedBf16: negative dimension");
    const size_t count = static_cast<size_t>(num_panels() * k_pairs * kWidth);
    words = aligned_alloc_floats(std::max<size_t>(count, 1));
    std::memset(words.get(), 0, std::max<size_t>(count, 1) * sizeof(float));
}

std::vector<float> unpack_kn(const PackedMatrix& m) {
    if (m.bf16()) throw std::invalid_argument("unpack_kn: the matrix is already bf16");
    if (m.int8()) throw std::invalid_argument("unpack_kn: the matrix is already int8");
    const int64_t K = m.k(), N = m.n();
    const int w = m.panel_width();
    std::vector<float> b(static_cast<size_t>(K * N));
    for (int64_t n = 0; n < N; ++n)
        for (int64_t k = 0; k < K; ++k) b[static_cast<size_t>(k * N + n)] = m.panel(n / w)[k * w + n % w];
    return b;
}

PackedMatrix pack_weights_kn_bf16(const float* b, int64_t K, int64_t N, int64_t ldb) {
    if (K < 0 || N < 0) throw std::invalid_argument("pack_weights_kn_bf16: negative dimension");
    if (N > 0 && K > 0 && (b == nullptr || ldb < N)) throw std::invalid_argument("pack_weights_kn_bf16: null matrix or ldb < N");
    auto p = std::make_shared<PackedBf16>(K, N);
    constexpr int w = PackedBf16::kWidth;
    for (int64_t j = 0; j < p->num_panels(); ++j) {
        uint32_t* dst = p->panel(j);
        const int64_t cols = std::min<int64_t>(w, N - j * w);
        for (int64_t k = 0; k < K; ++k) {
            const int shift = (k % 2) * 16;
            uint32_t* row = dst + (k / 2) * w;
            for (int64_t c = 0; c < cols; ++c)
                row[c] |= static_cast<uint32_t>(bf16_from_float(b[k * ldb + j * w + c])) << shift;
        }
    }
    PackedMatrix m(K, N, Isa::Scalar);   // a shell: set_bf16 releases its fp32 storage
    m.set_bf16(std::move(p));
    return m;
}

void convert_to_bf16(PackedMatrix& m) {
    if (m.bf16()) return;
    const std::vector<float> b = unpack_kn(m);
    m = pack_weights_kn_bf16(b.data(), m.k(), m.n(), m.n());
}

PackedMatrix pack_weights_bf16(const float* w, int64_t N, int64_t K, int64_t ldw) {
    PackedMatrix m = pack_weights(w, N, K, ldw);
    convert_to_bf16(m);
    return m;
}

}  // namespace exot
