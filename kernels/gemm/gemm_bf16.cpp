// bf16 GEMM driver: rounding and packing, the blocking and threading around the microkernels,
// the portable microkernel, and the plain reference.
#include "kernels/gemm/gemm_bf16.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "engine/thread_pool.h"
#include "kernels/gemm/x86/gemm_bf16_x86.h"

namespace exot {

using gemm_bf16_detail::Bf16Kernel;
using gemm_bf16_detail::Bf16Pair;
using gemm_bf16_detail::Bf16Tile;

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
    if (bf16_available()) return gemm_bf16_detail::bf16_convert_rows_avx512(src, lds, rows, K, dst, ldd);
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

// ---------------------------------------------------------------------------------------------
// Portable microkernel: the same bf16 products, widened to fp32 (for an ISA limit lowered below
// AVX512_BF16 after the weights were converted).

namespace {

constexpr int kPortableMr = 4;

inline float lo_half(uint32_t w) { return float_from_bf16(static_cast<uint16_t>(w & 0xFFFFu)); }
inline float hi_half(uint32_t w) { return float_from_bf16(static_cast<uint16_t>(w >> 16)); }

void portable_tile(const Bf16Tile& t) {
    constexpr int w = PackedBf16::kWidth;
    float acc[kPortableMr][w] = {};
    for (int64_t p = 0; p < t.kp; ++p) {
        const uint32_t* b = t.b + p * w;
        const int64_t ap = t.a_seg ? t.a_seg[p / t.a_seg_pairs] / 2 + p % t.a_seg_pairs : p;
        for (int r = 0; r < t.mr; ++r) {
            const uint32_t a = t.a[r * t.lda + ap];   // may alias the bf16 elements
            const float a0 = lo_half(a), a1 = hi_half(a);
            for (int j = 0; j < w; ++j) acc[r][j] += a0 * lo_half(b[j]) + a1 * hi_half(b[j]);
        }
    }
    for (int r = 0; r < t.mr; ++r)
        for (int j = 0; j < t.nr; ++j) t.c[r * t.ldc + j] = gemm_bf16_detail::bf16_tile_finish(t, r, j, acc[r][j]);
}

Bf16Kernel pick_kernel() {
    if (bf16_available()) return gemm_bf16_detail::gemm_bf16_kernel_avx512();
    return Bf16Kernel{kPortableMr, &portable_tile};
}

// ---------------------------------------------------------------------------------------------
// Driver

// kc_pairs bounds one B panel slice (256 pairs x 32 words = 32 KiB) so it stays in L1 while
// the tiles of A stream past it; mc bounds the rows a task stages (mc x kc bf16 in L2); nc the
// columns a task sweeps.
struct Blocking {
    int64_t kc_pairs = 256;
    int64_t mc = 168;
    int64_t nc = 512;
};
Blocking g_blocking;

struct Problem {
    int64_t M;
    const float* A;          // [M, lda], or null when rows come from fill or conv
    int64_t lda;
    const GemmRowFill* fill;
    const PackedBf16* B;
    float* C;
    int64_t ldc;
    GemmEpilogue ep;
    const DirectConvA* conv = nullptr;   // A's rows are the output pixels of this convolution
};

template <typename T>
T* thread_buffer(AlignedPtr& buf, size_t& cap, size_t bytes) {
    const size_t floats = (bytes + sizeof(float) - 1) / sizeof(float);
    if (floats > cap) {
        buf = aligned_alloc_floats(floats);
        cap = floats;
    }
    return reinterpret_cast<T*>(buf.get());
}

// This thread's staged A rows in bf16 (ld words per row), and the fp32 rows a fill writes.
Bf16Pair* a_words_buffer(size_t words) {
    thread_local AlignedPtr buf;
    thread_local size_t cap = 0;
    return thread_buffer<Bf16Pair>(buf, cap, words * sizeof(Bf16Pair));
}
float* fill_buffer(size_t floats) {
    thread_local AlignedPtr buf;
    thread_local size_t cap = 0;
    return thread_buffer<float>(buf, cap, floats * sizeof(float));
}

// Row stride of the staged A in words: at least k_pairs, not a multiple of 1 KiB (rows a
// multiple of 4 KiB apart would share L1 sets).
int64_t staged_stride(int64_t k_pairs) {
    int64_t ld = (k_pairs + 15) / 16 * 16;
    if ((ld * 4) % 1024 == 0) ld += 16;
    return ld;
}

struct Grid {
    int64_t m_tiles, n_panels, bm, bn;
    int64_t tasks() const { return bm * bn; }
};

Grid make_grid(int64_t M, int64_t N, int mr, int threads, bool rows_filled, const DirectConvA* conv = nullptr) {
    constexpr int w = PackedBf16::kWidth;
    Grid g;
    g.m_tiles = conv ? conv->Ho * conv->tiles_per_row(mr) : (M + mr - 1) / mr;
    g.n_panels = (N + w - 1) / w;
    const int64_t mc_tiles = std::max<int64_t>(1, g_blocking.mc / mr);
    const int64_t nc_panels = std::max<int64_t>(1, g_blocking.nc / w);
    g.bm = (g.m_tiles + mc_tiles - 1) / mc_tiles;
    g.bn = (g.n_panels + nc_panels - 1) / nc_panels;
    if (threads > 1) {
        // As in the fp32 driver: a task count that is a multiple of the threads, splitting the
        // side with the larger operand (M also when its rows are generated: costly to repeat).
        const int64_t few = 8 * threads;
        const bool prefer_m = rows_filled || M >= N;
        while (g.tasks() % threads != 0 && g.tasks() < few) {
            const bool can_m = g.bm < g.m_tiles, can_n = g.bn < g.n_panels;
            if (can_m && (prefer_m || !can_n)) ++g.bm;
            else if (can_n) ++g.bn;
            else break;
        }
    }
    return g;
}

void run_task(const Problem& p, const Bf16Kernel& kern, const Grid& g, int64_t task) {
    constexpr int w = PackedBf16::kWidth;
    const int mr = kern.mr;
    const int64_t K = p.B->k, N = p.B->n, KP = p.B->k_pairs;
    const int64_t ib = task / g.bn, jb = task % g.bn;
    const int64_t t0 = g.m_tiles * ib / g.bm, t1 = g.m_tiles * (ib + 1) / g.bm;
    const int64_t j0 = g.n_panels * jb / g.bn, j1 = g.n_panels * (jb + 1) / g.bn;
    if (t0 >= t1 || j0 >= j1) return;
    const int64_t m0 = p.conv ? 0 : t0 * mr, rows = p.conv ? 0 : std::min<int64_t>(p.M, t1 * mr) - m0;

    // Stage the task's rows in bf16, all of K (generated rows are filled a tile at a time, so
    // the fp32 rows stay in L1). A direct convolution reads its bf16 input in place.
    const int64_t a_ld = p.conv ? 0 : staged_stride(KP);
    Bf16Pair* a = p.conv ? nullptr : a_words_buffer(static_cast<size_t>(rows * a_ld));
    uint16_t* a16 = reinterpret_cast<uint16_t*>(a);
    if (p.conv) {
        // nothing to stage
    } else if (p.fill) {
        const int64_t f_ld = (K + 15) / 16 * 16 + 16;
        float* f = fill_buffer(static_cast<size_t>(mr * f_ld));
        for (int64_t r0 = 0; r0 < rows; r0 += mr) {
            const int64_t n = std::min<int64_t>(mr, rows - r0);
            (*p.fill)(m0 + r0, n, f, f_ld);
            bf16_convert_rows(f, f_ld, n, K, a16 + r0 * 2 * a_ld, 2 * a_ld);
        }
    } else {
        bf16_convert_rows(p.A + m0 * p.lda, p.lda, rows, K, a16, 2 * a_ld);
    }

    // K blocks of equal length.
    // (Whole segments for a direct convolution.)
    const int64_t seg_pairs = p.conv ? p.conv->seg_len / 2 : 1;
    const int64_t nkb = (KP + g_blocking.kc_pairs - 1) / g_blocking.kc_pairs;
    const int64_t kcp = ((KP + nkb - 1) / nkb + seg_pairs - 1) / seg_pairs * seg_pairs;
    const GemmEpilogue& ep = p.ep;
    const bool res_last = ep.residual && (ep.post_scale || ep.residual_after_sum);
    Bf16Tile t;
    t.lda = p.conv ? static_cast<int64_t>(p.conv->stride) * p.conv->cin / 2 : a_ld;
    t.ldc = p.ldc;
    t.ldr = ep.ldr;
    t.relu = ep.relu;
    for (int64_t kb = 0; kb * kcp < KP; ++kb) {
        const int64_t p0 = kb * kcp;
        t.kp = std::min(kcp, KP - p0);
        t.first = kb == 0;
        t.last = p0 + t.kp >= KP;
        for (int64_t j = j0; j < j1; ++j) {
            const int64_t n0 = j * w;
            t.b = p.B->panel(j) + p0 * w;
            t.nr = static_cast<int>(std::min<int64_t>(w, N - n0));
            t.bias = ep.bias ? ep.bias + n0 : nullptr;
            t.post_scale = ep.post_scale ? ep.post_scale + n0 : nullptr;
            t.post_shift = ep.post_shift ? ep.post_shift + n0 : nullptr;
            for (int64_t i = t0; i < t1; ++i) {
                int64_t mi;
                if (p.conv) {
                    const DirectConvA::Tile ct = p.conv->tile(i, mr);
                    mi = ct.first;
                    t.mr = static_cast<int>(ct.rows);
                    t.a = reinterpret_cast<const Bf16Pair*>(p.conv->in_bf16 + ct.in_offset);
                    t.a_seg = p.conv->seg_offsets + p0 / seg_pairs;
                    t.a_seg_pairs = seg_pairs;
                } else {
                    mi = i * mr;
                    t.mr = static_cast<int>(std::min<int64_t>(mr, p.M - mi));
                    t.a = a + (mi - m0) * a_ld + p0;
                }
                t.c = p.C + mi * p.ldc + n0;
                const float* res = ep.residual ? ep.residual + mi * ep.ldr + n0 : nullptr;
                t.residual_first = res_last ? nullptr : res;
                t.residual_last = res_last ? res : nullptr;
                kern.run(t);
            }
        }
    }
}

// K == 0: only the epilogue on a zero product.
void run_empty_k(const Problem& p) {
    const GemmEpilogue& ep = p.ep;
    for (int64_t m = 0; m < p.M; ++m)
        for (int64_t n = 0; n < p.B->n; ++n) {
            float v = ep.bias ? ep.bias[n] : 0.f;
            if (ep.post_scale) v = v * ep.post_scale[n] + ep.post_shift[n];
            if (ep.residual) v += ep.residual[m * ep.ldr + n];
            if (ep.relu) v = std::max(v, 0.f);
            p.C[m * p.ldc + n] = v;
        }
}

void run_problem(const Problem& p, bool allow_threads) {
    if (p.M == 0 || p.B->n == 0) return;
    if (p.B->k == 0) return run_empty_k(p);
    const Bf16Kernel kern = pick_kernel();
    const double macs = static_cast<double>(p.M) * static_cast<double>(p.B->n) * static_cast<double>(p.B->k);
    ThreadPool* pool = nullptr;
    int threads = 1;
    if (allow_threads && macs >= 262144.0) {
        pool = &current_pool();
        threads = pool->size();
    }
    const Grid g = make_grid(p.M, p.B->n, kern.mr, threads, p.fill != nullptr || p.conv, p.conv);
    if (threads <= 1 || g.tasks() == 1) {
        for (int64_t task = 0; task < g.tasks(); ++task) run_task(p, kern, g, task);
        return;
    }
    pool->parallel_for(g.tasks(), [&](int64_t task, int) { run_task(p, kern, g, task); });
}

void check_args(int64_t M, const PackedBf16& B, float* C, int64_t ldc, const GemmEpilogue& ep) {
    if (M < 0) throw std::invalid_argument("gemm_bf16: negative M");
    if (M == 0 || B.n == 0) return;
    if (!C || ldc < B.n) throw std::invalid_argument("gemm_bf16: null C or ldc < N");
    if (ep.residual && ep.ldr < B.n) throw std::invalid_argument("gemm_bf16: residual ldr < N");
    if ((ep.post_scale == nullptr) != (ep.post_shift == nullptr))
        throw std::invalid_argument("gemm_bf16: post_scale and post_shift go together");
    if (ep.residual && ep.residual == C && !gemm_bf16_residual_may_be_output(B, ep))
        throw std::invalid_argument("gemm_bf16: with post_scale or residual_after_sum the residual may be C only "
                                    "when K is summed in one block");
}

}  // namespace

bool gemm_bf16_residual_may_be_output(const PackedBf16& B, const GemmEpilogue& ep) {
    if (!ep.post_scale && !ep.residual_after_sum) return true;
    return B.k_pairs <= g_blocking.kc_pairs;
}

void gemm_bf16_detail::set_gemm_bf16_blocking(int64_t kc_pairs, int64_t mc, int64_t nc) {
    if (kc_pairs > 0) g_blocking.kc_pairs = kc_pairs;
    if (mc > 0) g_blocking.mc = mc;
    if (nc > 0) g_blocking.nc = nc;
}

void gemm_bf16_packed(int64_t M, const float* A, int64_t lda, const PackedBf16& B, float* C, int64_t ldc,
                      const GemmEpilogue& ep, bool allow_threads) {
    check_args(M, B, C, ldc, ep);
    if (M > 0 && B.n > 0 && B.k > 0 && (!A || lda < B.k)) throw std::invalid_argument("gemm_bf16: null A or lda < K");
    run_problem(Problem{M, A, lda, nullptr, &B, C, ldc, ep}, allow_threads);
}

void gemm_bf16_packed_rows(int64_t M, const GemmRowFill& fill, const PackedBf16& B, float* C, int64_t ldc,
                           const GemmEpilogue& ep) {
    if (!fill) throw std::invalid_argument("gemm_bf16_packed_rows: empty fill function");
    check_args(M, B, C, ldc, ep);
    run_problem(Problem{M, nullptr, B.k, &fill, &B, C, ldc, ep}, true);
}

void gemm_bf16_direct_conv(const DirectConvA& a, const PackedBf16& B, float* C, int64_t ldc, const GemmEpilogue& ep) {
    const int64_t M = static_cast<int64_t>(a.Ho) * a.Wo;
    check_args(M, B, C, ldc, ep);
    if (!a.in_bf16 || !a.seg_offsets || a.seg_len <= 0 || a.seg_len % 2 != 0 || a.cin % 2 != 0 || B.k % a.seg_len != 0 ||
        a.stride <= 0)
        throw std::invalid_argument("gemm_bf16_direct_conv: invalid input description");
    Problem p{M, nullptr, B.k, nullptr, &B, C, ldc, ep};
    p.conv = &a;
    run_problem(p, true);
}

void gemm_bf16_reference(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
                         float* C, int64_t ldc, const GemmEpilogue& ep) {
    for (int64_t m = 0; m < M; ++m)
        for (int64_t n = 0; n < N; ++n) {
            double s = 0.0;
            for (int64_t k = 0; k < K; ++k)
                s += static_cast<double>(bf16_round(A[m * lda + k])) * static_cast<double>(bf16_round(B[k * ldb + n]));
            float v = static_cast<float>(s);
            if (ep.bias) v += ep.bias[n];
            if (ep.post_scale) v = v * ep.post_scale[n] + ep.post_shift[n];
            if (ep.residual) v += ep.residual[m * ep.ldr + n];
            if (ep.relu) v = std::max(v, 0.f);
            C[m * ldc + n] = v;
        }
}

}  // namespace exot
