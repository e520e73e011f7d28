// int8 quantisation and packing: the kernel level, A's row quantisation, B's per-column
// symmetric quantisation into vpdpbusd panels (gemm_int8.h).
#include "kernels/gemm/gemm_int8.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>

#include "engine/thread_pool.h"
#include "kernels/gemm/gemm_bf16.h"
#include "kernels/gemm/x86/gemm_x86.h"

namespace exot {

Isa int8_kernel_level() {
    const Isa level = active_isa_level();
    if (level == Isa::Avx512 && !cpu_features().avx512_vnni) return Isa::Scalar;
    return level;
}

int int8_panel_width(Isa level) { return level == Isa::Avx512 ? 32 : 16; }
int int8_weight_qmax(Isa level) { return level == Isa::Avx2 ? 64 : 127; }

PackedInt8::PackedInt8(int64_t k_, int64_t n_, Isa level_)
    : k(k_), n(n_), k_quads((k_ + 3) / 4), width(int8_panel_width(level_)), level(level_), qmax(int8_weight_qmax(level_)) {
    if (k_ < 0 || n_ < 0) throw std::invalid_argument("PackedInt8: negative dimension");
    const size_t count = static_cast<size_t>(num_panels() * k_quads * width);
    words = aligned_alloc_floats(std::max<size_t>(count, 1));
    std::memset(words.get(), 0, std::max<size_t>(count, 1) * sizeof(float));
    scale.assign(static_cast<size_t>(num_panels() * width), 0.f);
    sum.assign(static_cast<size_t>(num_panels() * width), 0);
}

int8_t PackedInt8::q(int64_t kk, int64_t nn) const {
    const uint32_t w = panel(nn / width)[(kk / 4) * width + nn % width];
    return static_cast<int8_t>(static_cast<uint8_t>(w >> (8 * (kk % 4))));
}

namespace {

void quantize_row_plain(const float* s, int64_t K, uint8_t* d, float* scale, int32_t* zero) {
    float lo = 0.f, hi = 0.f;
    bool finite = true;
    for (int64_t k = 0; k < K; ++k) {
        if (!std::isfinite(s[k])) finite = false;
        lo = std::min(lo, s[k]);
        hi = std::max(hi, s[k]);
    }
    const int64_t padded = (K + 3) / 4 * 4;
    if (!finite || hi == lo) {
        std::memset(d, 0, static_cast<size_t>(padded));
        *scale = finite ? 0.f : std::nanf("");
        *zero = 0;
        return;
    }
    const float inv = 255.f / (hi - lo);
    const int zp = static_cast<int>(std::nearbyint(-lo * inv));   // to nearest even (the default rounding)
    for (int64_t k = 0; k < K; ++k) {
        const int q = static_cast<int>(std::nearbyint(s[k] * inv)) + zp;
        d[k] = static_cast<uint8_t>(std::min(255, std::max(0, q)));
    }
    for (int64_t k = K; k < padded; ++k) d[k] = static_cast<uint8_t>(zp);
    *scale = (hi - lo) / 255.f;
    *zero = zp;
}

}  // namespace

Int8Code int8_tensor_code(const float* x, int64_t n) {
    // At most kChunks ranges, reduced in parallel (min and max are exact, so the split changes
    // nothing); on the stack, as this runs once per convolution per frame.
    constexpr int64_t kChunks = 64, kMinChunk = 1 << 15;
    const int64_t chunk = std::max(kMinChunk, (n + kChunks - 1) / kChunks);
    const int64_t chunks = (n + chunk - 1) / chunk;
    float lo[kChunks], hi[kChunks];
    bool finite[kChunks];
    const bool simd = active_isa() != Isa::Scalar;
    current_pool().parallel_for(chunks, [&](int64_t c, int) {
        const float* s = x + c * chunk;
        const int64_t m = std::min(n - c * chunk, chunk);
        float l = 0.f, h = 0.f;
        bool ok = true;
        if (simd) {
            ok = gemm_detail::int8_range_avx2(s, m, &l, &h);
        } else {
            for (int64_t i = 0; i < m; ++i) {
                ok &= std::isfinite(s[i]);
                l = std::min(l, s[i]);
                h = std::max(h, s[i]);
            }
        }
        lo[c] = l;
        hi[c] = h;
        finite[c] = ok;
    });
    float l = 0.f, h = 0.f;
    for (int64_t c = 0; c < chunks; ++c) {
        if (!finite[c]) return Int8Code{std::nanf(""), 0.f, 0};
        l = std::min(l, lo[c]);
        h = std::max(h, hi[c]);
    }
    if (h == l) return Int8Code{0.f, 0.f, 0};
    const float inv = 255.f / (h - l);
    return Int8Code{(h - l) / 255.f, inv, static_cast<int32_t>(std::nearbyint(-l * inv))};
}

void int8_quantize_with(const Int8Code& code, const float* src, int64_t n, uint8_t* dst) {
    if (!(code.scale > 0.f)) {   // all zero, or not finite (NaN scale)
        std::memset(dst, static_cast<int>(code.zero), static_cast<size_t>(n));
        return;
    }
    if (active_isa() != Isa::Scalar) return gemm_detail::int8_quantize_with_avx2(code.inv, code.zero, src, n, dst);
    for (int64_t k = 0; k < n; ++k) {
        const int q = static_cast<int>(std::nearbyint(src[k] * code.inv)) + code.zero;
        dst[k] = static_cast<uint8_t>(std::min(255, std::max(0, q)));
    }
}

void int8_quantize_rows(const float* src, int64_t lds, int64_t rows, int64_t K, uint8_t* dst, int64_t ldd,
                        float* scales, int32_t* zeros) {
    if (active_isa() == Isa::Avx512)
        return gemm_detail::int8_quantize_rows_avx512(src, lds, rows, K, dst, ldd, scales, zeros);
    if (active_isa() != Isa::Scalar)
        return gemm_detail::int8_quantize_rows_avx2(src, lds, rows, K, dst, ldd, scales, zeros);
    for (int64_t r = 0; r < rows; ++r) quantize_row_plain(src + r * lds, K, dst + r * ldd, scales + r, zeros + r);
}

void pack_int8_strided(const float* b, int64_t K, int64_t N, int64_t ld_k, int64_t ld_n, PackedInt8& p) {
    if (K < 0 || N < 0) throw std::invalid_argument("pack_int8_strided: negative dimension");
    // 255 * 127 per product: longer sums could overflow the int32 accumulators.
    if (K > 65536) throw std::invalid_argument("pack_int8_strided: K above 65536 could overflow the int32 sums");
    const Isa level = int8_kernel_level();
    const bool fresh = p.k != K || p.n != N || p.level != level;
    if (fresh) p = PackedInt8(K, N, level);   // zero-filled
    if (K == 0 || N == 0) {   // no words; b may be null
        std::fill(p.scale.begin(), p.scale.end(), 0.f);
        std::fill(p.sum.begin(), p.sum.end(), 0);
        return;
    }
    // The SIMD forms write every word, scale and sum of the N columns (the panels' columns past N
    // stay zero from construction).
    if (active_isa() != Isa::Scalar && (ld_k == 1 || ld_n == 1)) {
        uint32_t* words = p.panel(0);
        if (ld_n == 1) return gemm_detail::int8_pack_rows_avx2(b, K, N, ld_k, p.width, p.qmax, words, p.scale.data(), p.sum.data());
        return gemm_detail::int8_pack_columns_avx2(b, K, N, ld_n, p.width, p.qmax, words, p.scale.data(), p.sum.data());
    }
    if (!fresh) {   // the plain loop ORs codes into zeroed words
        std::memset(p.words.get(), 0, static_cast<size_t>(p.num_panels() * p.k_quads * p.width) * sizeof(uint32_t));
        std::fill(p.scale.begin(), p.scale.end(), 0.f);
        std::fill(p.sum.begin(), p.sum.end(), 0);
    }
    const int w = p.width;
    const float qmax = static_cast<float>(p.qmax);
    for (int64_t n = 0; n < N; ++n) {
        const float* src = b + n * ld_n;
        float amax = 0.f;
        bool finite = true;
        for (int64_t k = 0; k < K; ++k) {
            const float v = src[k * ld_k];
            finite &= std::isfinite(v);
            amax = std::max(amax, std::abs(v));
        }
        if (!finite) {   // codes 0, scale NaN: the column's products come out NaN, as in fp32
            p.scale[static_cast<size_t>(n)] = std::nanf("");
            continue;
        }
        const float inv = amax > 0.f ? qmax / amax : 0.f;
        uint32_t* col = p.panel(n / w) + n % w;
        int32_t sum = 0;
        for (int64_t k = 0; k < K; ++k) {
            const int q = static_cast<int>(std::min(qmax, std::max(-qmax, std::nearbyint(src[k * ld_k] * inv))));
            sum += q;
            col[(k / 4) * w] |= static_cast<uint32_t>(static_cast<uint8_t>(static_cast<int8_t>(q))) << (8 * (k % 4));
        }
        p.scale[static_cast<size_t>(n)] = amax / qmax;
        p.sum[static_cast<size_t>(n)] = sum;
    }
}

PackedMatrix pack_weights_kn_int8(const float* b, int64_t K, int64_t N, int64_t ldb) {
    if (K < 0 || N < 0) throw std::invalid_argument("pack_weights_kn_int8: negative dimension");
    if (N > 0 && K > 0 && (b == nullptr || ldb < N)) throw std::invalid_argument("pack_weights_kn_int8: null matrix or ldb < N");
    if (K > 65536) throw std::invalid_argument("pack_weights_kn_int8: K above 65536 could overflow the int32 sums");
    for (int64_t k = 0; k < K; ++k)
        for (int64_t n = 0; n < N; ++n)
            if (!std::isfinite(b[k * ldb + n])) throw std::invalid_argument("pack_weights_kn_int8: a weight is not finite");
    auto p = std::make_shared<PackedInt8>(K, N, int8_kernel_level());
    pack_int8_strided(b, K, N, ldb, 1, *p);
    PackedMatrix m(K, N, Isa::Scalar);   // a shell: set_int8 releases its fp32 storage
    m.set_int8(std::move(p));
    return m;
}

void convert_to_int8(PackedMatrix& m) {
    if (m.int8()) return;
    if (m.bf16()) throw std::invalid_argument("convert_to_int8: the matrix is bf16");
    const std::vector<float> b = unpack_kn(m);
    m = pack_weights_kn_int8(b.data(), m.k(), m.n(), m.n());
}

PackedMatrix pack_weights_int8(const float* w, int64_t N, int64_t K, int64_t ldw) {
    PackedMatrix m = pack_weights(w, N, K, ldw);
    convert_to_int8(m);
    return m;
}

}  // namespace exot
