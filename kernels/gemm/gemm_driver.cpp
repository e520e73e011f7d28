// The parts of the GEMM driver (gemm_driver.h) that do not depend on the element type.
#include "kernels/gemm/gemm_driver.h"

namespace exot {
namespace gemm_detail {

Blocking g_blocking;

void set_gemm_blocking(int64_t kc, int64_t mc, int64_t nc, int64_t alias_bytes) {
    if (kc > 0) g_blocking.kc = kc;
    if (mc > 0) g_blocking.mc = mc;
    if (nc > 0) g_blocking.nc = nc;
    if (alias_bytes >= 0) g_blocking.alias_bytes = alias_bytes;
}

bool stride_aliases(int64_t lda) {
    return g_blocking.alias_bytes > 0 && (lda * static_cast<int64_t>(sizeof(float))) % g_blocking.alias_bytes == 0;
}

int64_t padded_stride(int64_t cols) {
    int64_t ld = (cols + 15) / 16 * 16 + 16;
    if ((ld * static_cast<int64_t>(sizeof(float))) % 2048 == 0) ld += 16;
    return ld;
}

void prefetch_range(const void* begin, const void* end) {
    const uintptr_t first = reinterpret_cast<uintptr_t>(begin) & ~uintptr_t{63};
    for (const char* q = reinterpret_cast<const char*>(first); q < static_cast<const char*>(end); q += 64)
        __builtin_prefetch(q, 0, 3);
}

Grid make_grid(int64_t M, int64_t N, int mr, int width, int threads, bool rows_filled, const DirectConvA* conv) {
    Grid g;
    g.m_tiles = conv ? conv->Ho * conv->tiles_per_row(mr) : (M + mr - 1) / mr;
    g.n_panels = (N + width - 1) / width;
    const int64_t mc_tiles = std::max<int64_t>(1, g_blocking.mc / mr);
    const int64_t nc_panels = std::max<int64_t>(1, g_blocking.nc / width);
    g.bm = (g.m_tiles + mc_tiles - 1) / mc_tiles;
    g.bn = (g.n_panels + nc_panels - 1) / nc_panels;
    if (threads > 1) {
        // Few tasks: at least tasks_per_thread per thread (so a thread slowed by another process
        // takes fewer of them), their count a multiple of the thread count so no thread idles at
        // the end. Split the side whose operand is larger (each task reads all of the other side's
        // block): M when A is the bigger matrix (or its rows are generated, which is costly to
        // repeat), N when the weights are.
        const int64_t few = 8 * threads, want = std::min(few, g_blocking.tasks_per_thread * threads);
        const bool prefer_m = rows_filled || M >= N;
        while (g.tasks() < few && (g.tasks() % threads != 0 || g.tasks() < want)) {
            const bool can_m = g.bm < g.m_tiles, can_n = g.bn < g.n_panels;
            if (can_m && (prefer_m || !can_n)) ++g.bm;
            else if (can_n) ++g.bn;
            else break;
        }
    }
    return g;
}

KBlocks k_blocks(int64_t K, int64_t k_block, int64_t k_first, int64_t granule) {
    const bool fixed_blocks = k_block > 0;
    const int64_t kc_pref = fixed_blocks ? std::min(k_block, K) : g_blocking.kc;
    const int64_t nkb_pref = (K + kc_pref - 1) / kc_pref;
    int64_t kc_max = fixed_blocks ? kc_pref : (K + nkb_pref - 1) / nkb_pref;
    if (!fixed_blocks) kc_max = (kc_max + granule - 1) / granule * granule;
    const int64_t kc_first = fixed_blocks && k_first > 0 ? std::min(k_first, K) : std::min(kc_max, K);
    return KBlocks{kc_first, kc_max, 1 + (K - kc_first + kc_max - 1) / kc_max};
}

}  // namespace gemm_detail
}  // namespace exot
