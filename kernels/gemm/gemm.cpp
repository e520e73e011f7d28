// GEMM driver: weight packing, the blocking and threading around the per-ISA microkernels,
// the portable microkernel, and the plain reference.
#include "kernels/gemm/gemm.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

#include "engine/thread_pool.h"
#include "kernels/gemm/gemm_bf16.h"
#include "kernels/gemm/gemm_substitute.h"
#include "kernels/gemm/x86/gemm_x86.h"

namespace exot {

using gemm_detail::GemmKernel;
using gemm_detail::GemmTile;

// ---------------------------------------------------------------------------------------------
// Packing

PackedMatrix::PackedMatrix(int64_t k, int64_t n, Isa isa)
    : n_(n), k_(k), isa_(isa), width_(panel_width_for(isa)) {
    if (k < 0 || n < 0) throw std::invalid_argument("PackedMatrix: negative dimension");
    const size_t count = static_cast<size_t>(num_panels() * k_ * width_);
    data_ = aligned_alloc_floats(count);
    std::memset(data_.get(), 0, std::max<size_t>(count, 1) * sizeof(float));
}

namespace {

// dst gets panels of width w: dst[j*K*w + k*w + (n - j*w)] = B(k, n), zero past N.
// B(k, n) = src[k*ld + n] (kn) or src[n*ld + k] (nk).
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

}  // namespace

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

// ---------------------------------------------------------------------------------------------
// Portable microkernel: 4 rows x 16-column slices, accumulators in a small array the compiler
// keeps in (SSE) registers.

namespace {

constexpr int kScalarMr = 4;

void scalar_tile(const GemmTile& t) {
    GemmTile s = t;
    for (int j0 = 0; j0 < t.nr; j0 += 16) {
        float acc[kScalarMr][16] = {};
        const float* b = t.b + j0;
        for (int64_t k = 0; k < t.kc; ++k, b += t.b_stride) {
            const int64_t ak = t.a_seg ? t.a_seg[k / t.a_seg_len] + k % t.a_seg_len : k;
            for (int r = 0; r < t.mr; ++r) {
                const float av = t.a[r * t.lda + ak];
                for (int j = 0; j < 16; ++j) acc[r][j] += av * b[j];
            }
        }
        s.c = t.c + j0;
        s.nr = std::min(16, t.nr - j0);
        s.bias = t.bias ? t.bias + j0 : nullptr;
        s.post_scale = t.post_scale ? t.post_scale + j0 : nullptr;
        s.post_shift = t.post_shift ? t.post_shift + j0 : nullptr;
        s.residual = t.residual ? t.residual + j0 : nullptr;
        gemm_detail::store_tile_generic(&acc[0][0], 16, s);
    }
}

GemmKernel scalar_kernel() { return GemmKernel{kScalarMr, 16, &scalar_tile}; }

// ---------------------------------------------------------------------------------------------
// Driver

// Blocking: kc bounds one B panel slice (kc x 32 floats = 32 KiB at 256) so it stays in L1
// while the tiles of A stream past it; mc x kc is the A block a task re-reads from L2 for each
// panel; nc bounds the B columns (kc x nc in L2) a task sweeps.
//
// A is read in place rather than packed into slivers: on the machines measured (Zen 5) the
// broadcasts from 14 strided rows run as fast as from a packed sliver, so packing was pure
// overhead (up to 2x slower at N = 64, where each A element is used by only 2 panels).
struct Blocking {
    int64_t kc = 256;
    int64_t mc = 168;
    int64_t nc = 512;
    int64_t alias_bytes = 4096;   // row strides that are multiples of this are copied (0: never)
};
Blocking g_blocking;

struct BView {
    const float* data;   // panel j at data + j*K*width
    int64_t K, N;
    int width;
    Isa isa;
};

struct Problem {
    int64_t M;
    const float* A;          // [M, lda], or null when rows come from fill or conv
    int64_t lda;
    const GemmRowFill* fill;
    BView B;
    float* C;
    int64_t ldc;
    float alpha, beta;
    GemmEpilogue ep;
    const DirectConvA* conv = nullptr;   // A's rows are the output pixels of this convolution
};

GemmKernel pick_kernel(const BView& b) {
    const int isa = std::min(static_cast<int>(b.isa), static_cast<int>(active_isa()));
    if (isa >= static_cast<int>(Isa::Avx512) && b.width % 32 == 0) return gemm_detail::gemm_kernel_avx512();
    if (isa >= static_cast<int>(Isa::Avx2)) return gemm_detail::gemm_kernel_avx2();
    return scalar_kernel();
}

// Rows of A whose stride is a multiple of 4 KiB fall into one L1 set, and the 14 rows
// of a tile then evict each other (measured: 100 instead of 170 GFLOP/s at K = 1024). Such
// blocks are first copied to a buffer with a padded stride. (At 2 KiB the copy costs more than
// it saves.)
bool stride_aliases(int64_t lda) {
    return g_blocking.alias_bytes > 0 && (lda * static_cast<int64_t>(sizeof(float))) % g_blocking.alias_bytes == 0;
}

int64_t padded_stride(int64_t cols) {
    int64_t ld = (cols + 15) / 16 * 16 + 16;
    if ((ld * static_cast<int64_t>(sizeof(float))) % 2048 == 0) ld += 16;
    return ld;
}

// This thread's staging buffer for A rows (copied or filled), reused across calls.
float* a_stage_buffer(size_t floats) {
    thread_local AlignedPtr buf;
    thread_local size_t cap = 0;
    if (floats > cap) {
        buf = aligned_alloc_floats(floats);
        cap = floats;
    }
    return buf.get();
}

// Asks for the cache lines of [begin, end) ahead of use (into L2 and L1): the first pass over a
// weight panel otherwise waits on memory at the rate the hardware prefetcher ramps up, which
// measured 25-35% slower per node with cold caches than with warm ones.
inline void prefetch_range(const float* begin, const float* end) {
    const uintptr_t first = reinterpret_cast<uintptr_t>(begin) & ~uintptr_t{63};
    for (const char* q = reinterpret_cast<const char*>(first); q < reinterpret_cast<const char*>(end); q += 64)
        __builtin_prefetch(q, 0, 3);
}

// The task grid: M tiles split into bm blocks, N panels into bn blocks.
struct Grid {
    int64_t m_tiles, n_panels, bm, bn;
    int64_t tasks() const { return bm * bn; }
};

Grid make_grid(int64_t M, int64_t N, int mr, int width, int threads, bool rows_filled,
               const DirectConvA* conv = nullptr) {
    Grid g;
    g.m_tiles = conv ? conv->Ho * conv->tiles_per_row(mr) : (M + mr - 1) / mr;
    g.n_panels = (N + width - 1) / width;
    const int64_t mc_tiles = std::max<int64_t>(1, g_blocking.mc / mr);
    const int64_t nc_panels = std::max<int64_t>(1, g_blocking.nc / width);
    g.bm = (g.m_tiles + mc_tiles - 1) / mc_tiles;
    g.bn = (g.n_panels + nc_panels - 1) / nc_panels;
    if (threads > 1) {
        // Few tasks: make their count a multiple of the thread count so no thread idles at the
        // end. Split the side whose operand is larger (each task reads all of the other side's
        // block): M when A is the bigger matrix (or its rows are generated, which is costly to
        // repeat), N when the weights are.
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

// K blocks of equal length (a short last block would pay the C reload for little work),
// unless the caller fixed them to reproduce a reference's rounding (ep.k_block); chosen
// blocks are whole multiples of `granule` (a direct convolution's segment).
struct KBlocks {
    int64_t first, max, count;
};
KBlocks k_blocks(int64_t K, const GemmEpilogue& ep, int64_t granule) {
    const bool fixed_blocks = ep.k_block > 0;
    const int64_t kc_pref = fixed_blocks ? std::min(ep.k_block, K) : g_blocking.kc;
    const int64_t nkb_pref = (K + kc_pref - 1) / kc_pref;
    int64_t kc_max = fixed_blocks ? kc_pref : (K + nkb_pref - 1) / nkb_pref;
    if (!fixed_blocks) kc_max = (kc_max + granule - 1) / granule * granule;
    const int64_t kc_first = fixed_blocks && ep.k_first > 0 ? std::min(ep.k_first, K) : std::min(kc_max, K);
    return KBlocks{kc_first, kc_max, 1 + (K - kc_first + kc_max - 1) / kc_max};
}

void run_task(const Problem& p, const GemmKernel& kern, const Grid& g, int64_t task) {
    const int mr = kern.mr;
    const int width = p.B.width;
    const int64_t K = p.B.K, N = p.B.N;
    const int64_t ib = task / g.bn, jb = task % g.bn;
    const int64_t t0 = g.m_tiles * ib / g.bm, t1 = g.m_tiles * (ib + 1) / g.bm;
    const int64_t j0 = g.n_panels * jb / g.bn, j1 = g.n_panels * (jb + 1) / g.bn;
    if (t0 >= t1 || j0 >= j1) return;
    const int64_t m0 = p.conv ? 0 : t0 * mr, rows = p.conv ? 0 : std::min<int64_t>(p.M, t1 * mr) - m0;

    const KBlocks kbs = k_blocks(K, p.ep, p.conv ? p.conv->seg_len : 1);
    const int64_t kc_max = kbs.max, kc_first = kbs.first, nkb = kbs.count;

    // Where row m, column k of A is read: a_base[(m - m0) * a_ld + k - a_k0]. Generated rows are
    // filled once for all of K; aliasing strides are copied one K block at a time.
    enum class Stage { None, Copy, Fill } stage = Stage::None;
    if (p.fill) stage = Stage::Fill;
    else if (!p.conv && rows > 1 && stride_aliases(p.lda)) stage = Stage::Copy;
    // Generated rows and direct convolutions have no A matrix (p.A is null: no pointer
    // arithmetic on it).
    const float* a_base = stage == Stage::Fill || p.conv ? nullptr : p.A + m0 * p.lda;
    int64_t a_ld = p.lda;
    float* buf = nullptr;
    if (stage == Stage::Fill) {
        a_ld = padded_stride(K);
        buf = a_stage_buffer(static_cast<size_t>(rows * a_ld));
        (*p.fill)(m0, rows, buf, a_ld);
        a_base = buf;
    } else if (stage == Stage::Copy) {
        a_ld = padded_stride(std::max(kc_max, kc_first));
        buf = a_stage_buffer(static_cast<size_t>(rows * a_ld));
        a_base = buf;
    }

    GemmTile t;
    t.b_stride = width;
    t.ldc = p.ldc;
    t.lda = p.conv ? static_cast<int64_t>(p.conv->stride) * p.conv->cin : a_ld;
    t.alpha = p.alpha;
    t.ldr = p.ep.ldr;
    t.in_order = p.ep.k_block > 0;
    // With post_scale or residual_after_sum the affine step, residual and relu follow the whole
    // sum: the kernels apply them in registers on the last K block.
    const bool post = p.ep.post_scale != nullptr || p.ep.residual_after_sum;
    const int64_t n_tiles = t1 - t0;
    for (int64_t kb = 0; kb < nkb; ++kb) {
        const int64_t k0 = kb == 0 ? 0 : kc_first + (kb - 1) * kc_max;
        const int64_t kc = kb == 0 ? kc_first : std::min<int64_t>(kc_max, K - k0);
        const bool first = kb == 0, last = kb == nkb - 1;
        const int64_t k0_next = k0 + kc;
        const int64_t kc_next = last ? 0 : std::min<int64_t>(kc_max, K - k0_next);
        int64_t a_k = k0;
        if (stage == Stage::Copy) {
            for (int64_t r = 0; r < rows; ++r)
                std::memcpy(buf + r * a_ld, p.A + (m0 + r) * p.lda + k0, static_cast<size_t>(kc) * sizeof(float));
            a_k = 0;
        }
        t.kc = kc;
        t.load_c = first ? p.beta != 0.f : true;
        t.beta = first ? p.beta : 1.f;
        t.relu = last && p.ep.relu;
        for (int64_t j = j0; j < j1; ++j) {
            const int64_t n0 = j * width;
            t.b = p.B.data + j * K * width + k0 * width;
            // The B slice the next pass will read: the next panel of this K block, or the first
            // panel of the next block. Fetched a share per tile, while this slice is in use.
            const float* b_next = nullptr;
            int64_t b_next_floats = 0;
            if (j + 1 < j1) {
                b_next = t.b + K * width;
                b_next_floats = kc * width;
            } else if (kc_next > 0) {
                b_next = p.B.data + j0 * K * width + k0_next * width;
                b_next_floats = kc_next * width;
            }
            // On the last panel of a K block, the A rows of each tile for the next block too.
            // (Copied blocks: the rows the next copy reads.)
            const bool prefetch_a = j + 1 == j1 && kc_next > 0 && stage != Stage::Fill && !p.conv;
            t.nr = static_cast<int>(std::min<int64_t>(width, N - n0));
            t.bias = first && p.ep.bias ? p.ep.bias + n0 : nullptr;
            t.post_scale = last && p.ep.post_scale ? p.ep.post_scale + n0 : nullptr;
            t.post_shift = last && p.ep.post_shift ? p.ep.post_shift + n0 : nullptr;
            for (int64_t i = t0; i < t1; ++i) {
                int64_t mi;
                if (p.conv) {
                    // Part of one output row: its first pixel's window in the padded input, one
                    // offset per K segment.
                    const DirectConvA::Tile ct = p.conv->tile(i, mr);
                    mi = ct.first;
                    t.mr = static_cast<int>(ct.rows);
                    t.a = p.conv->in + ct.in_offset;
                    t.a_seg = p.conv->seg_offsets + k0 / p.conv->seg_len;
                    t.a_seg_len = p.conv->seg_len;
                } else {
                    mi = i * mr;
                    t.mr = static_cast<int>(std::min<int64_t>(mr, p.M - mi));
                    t.a = a_base + (mi - m0) * a_ld + a_k;
                }
                t.c = p.C + mi * p.ldc + n0;
                t.residual = p.ep.residual && (post ? last : first) ? p.ep.residual + mi * p.ep.ldr + n0 : nullptr;
                if (b_next) {
                    const int64_t ti = i - t0;
                    prefetch_range(b_next + b_next_floats * ti / n_tiles, b_next + b_next_floats * (ti + 1) / n_tiles);
                }
                if (prefetch_a)
                    for (int r = 0; r < t.mr; ++r) {
                        const float* row = p.A + (mi + r) * p.lda + k0_next;
                        prefetch_range(row, row + kc_next);
                    }
                kern.run(t);
            }
        }
    }
}

// K == 0: the product is zero; only beta*C and the epilogue remain.
// (Generated rows have no columns then, so fill is not called.)
void run_empty_k(const Problem& p) {
    const int64_t N = p.B.N;
    for (int64_t m = 0; m < p.M; ++m) {
        float* c = p.C + m * p.ldc;
        for (int64_t n = 0; n < N; ++n) {
            float v = p.beta != 0.f ? p.beta * c[n] : 0.f;
            if (p.ep.bias) v += p.ep.bias[n];
            if (p.ep.post_scale) {
                v = v * p.ep.post_scale[n];
                v = v + p.ep.post_shift[n];
            }
            if (p.ep.residual) v += p.ep.residual[m * p.ep.ldr + n];
            if (p.ep.relu) v = std::max(v, 0.f);
            c[n] = v;
        }
    }
}

void run_problem(const Problem& p, bool allow_threads) {
    if (p.M == 0 || p.B.N == 0) return;
    if (p.B.K == 0) {
        run_empty_k(p);
        return;
    }
    const GemmKernel kern = pick_kernel(p.B);
    // Below ~2^18 multiply-adds (about 1.5 us on one AVX-512 core) a hand-off to the other
    // thread costs about as much as it saves.
    const double macs = static_cast<double>(p.M) * static_cast<double>(p.B.N) * static_cast<double>(p.B.K);
    ThreadPool* pool = nullptr;
    int threads = 1;
    if (allow_threads && macs >= 262144.0) {
        pool = &current_pool();
        threads = pool->size();
    }
    const Grid g = make_grid(p.M, p.B.N, kern.mr, p.B.width, threads, p.fill != nullptr || p.conv, p.conv);
    if (threads <= 1 || g.tasks() == 1) {
        for (int64_t task = 0; task < g.tasks(); ++task) run_task(p, kern, g, task);
        return;
    }
    pool->parallel_for(g.tasks(), [&](int64_t task, int) { run_task(p, kern, g, task); });
}

// A is checked by the caller (it is absent when rows are generated).
void check_packed_args(int64_t M, const PackedMatrix& B, float* C, int64_t ldc, const GemmEpilogue& ep) {
    if (M < 0) throw std::invalid_argument("gemm_packed: negative M");
    if (M == 0 || B.n() == 0) return;
    if (!C || ldc < B.n()) throw std::invalid_argument("gemm_packed: null C or ldc < N");
    if (ep.residual && ep.ldr < B.n()) throw std::invalid_argument("gemm_packed: residual ldr < N");
    if ((ep.post_scale == nullptr) != (ep.post_shift == nullptr))
        throw std::invalid_argument("gemm_packed: post_scale and post_shift go together");
    if (ep.residual == C && !gemm_residual_may_be_output(B, ep, ldc))
        throw std::invalid_argument("gemm_packed: the residual may be C only with ldr == ldc, and with post_scale or "
                                    "residual_after_sum only when K is summed in one block");
}

void packed_impl(int64_t M, const float* A, int64_t lda, const PackedMatrix& B, float* C, int64_t ldc,
                 const GemmEpilogue& ep, bool threads) {
    check_packed_args(M, B, C, ldc, ep);
    if (M > 0 && B.n() > 0 && B.k() > 0 && (!A || lda < B.k()))
        throw std::invalid_argument("gemm_packed: null A or lda < K");
    if (B.bf16()) return gemm_bf16_packed(M, A, lda, *B.bf16(), C, ldc, ep, threads);
    Problem p{M, A, lda, nullptr, BView{B.empty() ? nullptr : B.panel(0), B.k(), B.n(), B.panel_width(), B.isa()},
              C, ldc, 1.f, 0.f, ep};
    run_problem(p, threads);
}

void general_impl(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
                  bool trans_b, float* C, int64_t ldc, float alpha, float beta, bool threads) {
    check_dims("gemm", M, N, K);
    if (M == 0 || N == 0) return;
    if (!C || ldc < N) throw std::invalid_argument("gemm: null C or ldc < N");
    if (K > 0) {
        if (!A || lda < K) throw std::invalid_argument("gemm: null A or lda < K");
        if (!B || ldb < (trans_b ? K : N)) throw std::invalid_argument("gemm: null B or ldb too small");
    }
    const Isa isa = active_isa();
    const int width = PackedMatrix::panel_width_for(isa);
    const int64_t panels = (N + width - 1) / width;
    // B packed per call into this thread's buffer.
    thread_local AlignedPtr bbuf;
    thread_local size_t bcap = 0;
    const size_t need = static_cast<size_t>(std::max<int64_t>(1, panels * K * width));
    if (need > bcap) {
        bbuf = aligned_alloc_floats(need);
        bcap = need;
    }
    if (K > 0) pack_panels(bbuf.get(), B, K, N, ldb, trans_b, width, 0, panels);
    Problem p{M, A, lda, nullptr, BView{bbuf.get(), K, N, width, isa}, C, ldc, alpha, beta, GemmEpilogue{}};
    if (alpha == 0.f && K > 0) p.B.K = 0;   // C = beta * C, without 0 * inf surprises
    run_problem(p, threads);
}

}  // namespace

// Tuning hook for measurements (not part of the public header).
namespace gemm_detail {
void set_gemm_blocking(int64_t kc, int64_t mc, int64_t nc, int64_t alias_bytes) {
    if (kc > 0) g_blocking.kc = kc;
    if (mc > 0) g_blocking.mc = mc;
    if (nc > 0) g_blocking.nc = nc;
    if (alias_bytes >= 0) g_blocking.alias_bytes = alias_bytes;
}
}  // namespace gemm_detail

void gemm_packed(int64_t M, const float* A, int64_t lda, const PackedMatrix& B, float* C, int64_t ldc,
                 const GemmEpilogue& ep) {
    if (const GemmSubstitute* sub = gemm_substitute()) return sub->gemm_packed(M, A, lda, B, C, ldc, ep);
    packed_impl(M, A, lda, B, C, ldc, ep, true);
}

void gemm_packed_serial(int64_t M, const float* A, int64_t lda, const PackedMatrix& B, float* C, int64_t ldc,
                        const GemmEpilogue& ep) {
    packed_impl(M, A, lda, B, C, ldc, ep, false);
}

void gemm_packed_rows(int64_t M, const GemmRowFill& fill, const PackedMatrix& B, float* C, int64_t ldc,
                      const GemmEpilogue& ep) {
    if (!fill) throw std::invalid_argument("gemm_packed_rows: empty fill function");
    check_packed_args(M, B, C, ldc, ep);
    if (B.bf16()) return gemm_bf16_packed_rows(M, fill, *B.bf16(), C, ldc, ep);
    Problem p{M, nullptr, B.k(), &fill,
              BView{B.empty() ? nullptr : B.panel(0), B.k(), B.n(), B.panel_width(), B.isa()}, C, ldc, 1.f, 0.f, ep};
    run_problem(p, true);
}

bool gemm_residual_may_be_output(const PackedMatrix& B, const GemmEpilogue& ep, int64_t ldc) {
    if (ep.ldr != ldc) return false;
    if (B.bf16()) return gemm_bf16_residual_may_be_output(*B.bf16(), ep);
    // The residual joins the first K block's store, or the last one, which is then the only one.
    if (!ep.post_scale && !ep.residual_after_sum) return true;
    return B.k() == 0 || k_blocks(B.k(), ep, 1).count == 1;
}

void gemm_packed_direct_conv(const DirectConvA& a, const PackedMatrix& B, float* C, int64_t ldc,
                             const GemmEpilogue& ep) {
    const int64_t M = static_cast<int64_t>(a.Ho) * a.Wo;
    if (B.bf16()) return gemm_bf16_direct_conv(a, *B.bf16(), C, ldc, ep);
    check_packed_args(M, B, C, ldc, ep);
    if (!a.in || !a.seg_offsets || a.seg_len <= 0 || B.k() % a.seg_len != 0 || a.stride <= 0 || a.cin <= 0)
        throw std::invalid_argument("gemm_packed_direct_conv: invalid input description");
    if (ep.k_block > 0 && (ep.k_block % a.seg_len != 0 || (ep.k_first > 0 && ep.k_first % a.seg_len != 0)))
        throw std::invalid_argument("gemm_packed_direct_conv: K blocks must be whole segments");
    Problem p{M, nullptr, B.k(), nullptr,
              BView{B.empty() ? nullptr : B.panel(0), B.k(), B.n(), B.panel_width(), B.isa()}, C, ldc, 1.f, 0.f, ep};
    p.conv = &a;
    run_problem(p, true);
}

void gemm(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
          bool trans_b, float* C, int64_t ldc, float alpha, float beta) {
    if (const GemmSubstitute* sub = gemm_substitute()) return sub->gemm(M, N, K, A, lda, B, ldb, trans_b, C, ldc, alpha, beta);
    general_impl(M, N, K, A, lda, B, ldb, trans_b, C, ldc, alpha, beta, true);
}

void gemm_serial(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
                 bool trans_b, float* C, int64_t ldc, float alpha, float beta) {
    general_impl(M, N, K, A, lda, B, ldb, trans_b, C, ldc, alpha, beta, false);
}

void gemm_reference(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
                    bool trans_b, float* C, int64_t ldc, float alpha, float beta) {
    for (int64_t m = 0; m < M; ++m) {
        for (int64_t n = 0; n < N; ++n) {
            double s = 0.0;
            for (int64_t k = 0; k < K; ++k) {
                const double b = trans_b ? B[n * ldb + k] : B[k * ldb + n];
                s += static_cast<double>(A[m * lda + k]) * b;
            }
            double v = static_cast<double>(alpha) * s;
            if (beta != 0.f) v += static_cast<double>(beta) * C[m * ldc + n];
            C[m * ldc + n] = static_cast<float>(v);
        }
    }
}

}  // namespace exot
