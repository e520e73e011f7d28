#include "kernels/conv/winograd.h"

#include <algorithm>
#include <stdexcept>

#include "engine/cpu_features.h"
#include "engine/scratch.h"
#include "engine/thread_pool.h"
#include "kernels/conv/conv2d.h"
#include "kernels/conv/x86/winograd_x86.h"
#include "kernels/gemm/gemm_bf16.h"

namespace exot {
namespace x86 {
namespace portable {
#include "kernels/conv/x86/winograd_transforms.inc"
}  // namespace portable
}  // namespace x86

namespace {

// G (alpha x 3), the weight transform, in double (done once at load).
const double kG2[4][3] = {{1, 0, 0}, {0.5, 0.5, 0.5}, {0.5, -0.5, 0.5}, {0, 0, 1}};
const double kG4[6][3] = {{1.0 / 4, 0, 0},
                          {-1.0 / 6, -1.0 / 6, -1.0 / 6},
                          {-1.0 / 6, 1.0 / 6, -1.0 / 6},
                          {1.0 / 24, 1.0 / 12, 1.0 / 6},
                          {1.0 / 24, -1.0 / 12, 1.0 / 6},
                          {0, 0, 1}};

double g_at(int m, int i, int k) { return m == 2 ? kG2[i][k] : kG4[i][k]; }

// Tiles per transform task, and GEMM rows per task: fixed (not derived from the thread count),
// so a frame's tasks are the same however many threads take them.
constexpr int64_t kTilesPerTask = 8;
constexpr int64_t kRowsPerGemmTask = 112;   // 8 AVX-512 tiles of 14 rows

struct Geometry {
    int Ho, Wo, tiles_x, tiles_y;
    int64_t T;
};

Geometry geometry(const WinogradConv& w, int H, int W) {
    Geometry g;
    g.Ho = conv_out_size(H, 3, 1, w.pad);
    g.Wo = conv_out_size(W, 3, 1, w.pad);
    g.tiles_x = (g.Wo + w.m - 1) / w.m;
    g.tiles_y = (g.Ho + w.m - 1) / w.m;
    g.T = static_cast<int64_t>(g.tiles_x) * g.tiles_y;
    return g;
}

void input_tiles(Isa isa, int m, const float* in, int H, int W, int C, int pad, int tiles_x, int64_t T, int64_t t0,
                 int64_t t1, float* V, float* work) {
    if (isa == Isa::Avx512) return x86::avx512::winograd_input_tiles(m, in, H, W, C, pad, tiles_x, T, t0, t1, V, work);
    if (isa == Isa::Avx2) return x86::avx2::winograd_input_tiles(m, in, H, W, C, pad, tiles_x, T, t0, t1, V, work);
    x86::portable::winograd_input_tiles(m, in, H, W, C, pad, tiles_x, T, t0, t1, V, work);
}

void output_tiles(Isa isa, int m, const float* Mp, int Ho, int Wo, int N, int tiles_x, int64_t T, int64_t t0,
                  int64_t t1, const float* bias, const float* res, bool relu, float* out, float* work) {
    if (isa == Isa::Avx512)
        return x86::avx512::winograd_output_tiles(m, Mp, Ho, Wo, N, tiles_x, T, t0, t1, bias, res, relu, out, work);
    if (isa == Isa::Avx2)
        return x86::avx2::winograd_output_tiles(m, Mp, Ho, Wo, N, tiles_x, T, t0, t1, bias, res, relu, out, work);
    x86::portable::winograd_output_tiles(m, Mp, Ho, Wo, N, tiles_x, T, t0, t1, bias, res, relu, out, work);
}

}  // namespace

bool winograd_fits(const Conv2dShape& s) { return s.kh == 3 && s.kw == 3 && s.stride == 1; }

std::shared_ptr<WinogradConv> make_winograd(const Conv2dShape& s, const float* w_oihw, const float* bias,
                                            const float* scale, int m) {
    checked_conv_k(s, w_oihw, "make_winograd");
    if (!winograd_fits(s)) throw std::invalid_argument("make_winograd: only 3x3 stride-1 convolutions");
    if (m != 2 && m != 4) throw std::invalid_argument("make_winograd: tile must be 2 or 4");
    auto w = std::make_shared<WinogradConv>();
    w->m = m;
    w->cin = s.cin;
    w->cout = s.cout;
    w->pad = s.pad;
    const int A = w->alpha();
    // U[p][ci][o] = (G g G^T)[p] * scale[o]
    std::vector<float> U(static_cast<size_t>(A) * A * s.cin * s.cout);
    for (int o = 0; o < s.cout; ++o)
        for (int ci = 0; ci < s.cin; ++ci) {
            const float* g = w_oihw + (static_cast<int64_t>(o) * s.cin + ci) * 9;
            double gg[6][3];   // G g
            for (int i = 0; i < A; ++i)
                for (int k = 0; k < 3; ++k)
                    gg[i][k] = g_at(m, i, 0) * g[k] + g_at(m, i, 1) * g[3 + k] + g_at(m, i, 2) * g[6 + k];
            const double f = scale ? scale[o] : 1.0;
            for (int i = 0; i < A; ++i)
                for (int j = 0; j < A; ++j) {
                    const double v = gg[i][0] * g_at(m, j, 0) + gg[i][1] * g_at(m, j, 1) + gg[i][2] * g_at(m, j, 2);
                    U[((static_cast<size_t>(i) * A + j) * s.cin + ci) * s.cout + o] = static_cast<float>(v * f);
                }
        }
    for (int p = 0; p < A * A; ++p)
        w->u.push_back(pack_weights_kn(U.data() + static_cast<size_t>(p) * s.cin * s.cout, s.cin, s.cout, s.cout));
    if (bias) w->bias.assign(bias, bias + s.cout);
    return w;
}

std::shared_ptr<WinogradConv> make_winograd(const Conv2dLayer& c, int m) {
    const Conv2dShape& s = c.s;
    if (c.w.empty() || c.w.bf16()) throw std::invalid_argument("make_winograd: needs a prepared fp32 layer");
    if (c.bias_row) throw std::invalid_argument("make_winograd: bias rows are for 1x1 layers");
    // Back from the packed [K, cout] matrix to OIHW.
    const std::vector<float> kn = unpack_kn(c.w);
    const bool blocked = c.cblock > 0 && c.cblock < s.cin;
    std::vector<float> oihw(static_cast<size_t>(s.cout) * s.cin * 9);
    for (int ci = 0; ci < s.cin; ++ci)
        for (int t = 0; t < 9; ++t) {
            const int64_t k = blocked ? (static_cast<int64_t>(ci / c.cblock) * 9 + t) * c.cblock + ci % c.cblock
                                      : static_cast<int64_t>(t) * s.cin + ci;
            for (int o = 0; o < s.cout; ++o)
                oihw[(static_cast<size_t>(o) * s.cin + ci) * 9 + t] = kn[static_cast<size_t>(k * s.cout + o)];
        }
    // A batch norm kept after the sum: (conv + b) * scale + shift = conv with W * scale + (b * scale + shift).
    std::vector<float> bias = c.bias;
    const float* scale = nullptr;
    if (!c.bn_scale.empty()) {
        scale = c.bn_scale.data();
        if (bias.empty()) bias.assign(static_cast<size_t>(s.cout), 0.f);
        for (int o = 0; o < s.cout; ++o)
            bias[static_cast<size_t>(o)] = bias[static_cast<size_t>(o)] * c.bn_scale[static_cast<size_t>(o)] +
                                           c.bn_shift[static_cast<size_t>(o)];
    }
    return make_winograd(s, oihw.data(), bias.empty() ? nullptr : bias.data(), scale, m);
}

void convert_to_bf16(WinogradConv& w) {
    for (PackedMatrix& u : w.u)
        if (!u.bf16()) convert_to_bf16(u);
}

size_t winograd_scratch_floats(const WinogradConv& w, int H, int W) {
    const Geometry g = geometry(w, H, W);
    return static_cast<size_t>(w.points()) * static_cast<size_t>(g.T) * static_cast<size_t>(w.cin + w.cout);
}

void winograd_conv_nhwc(const WinogradConv& w, const float* in, int H, int W, float* out, const float* residual,
                        bool relu, float* scratch) {
    if (w.u.empty()) throw std::invalid_argument("winograd_conv_nhwc: layer not initialised");
    if (!in || !out || !scratch) throw std::invalid_argument("winograd_conv_nhwc: null input, output or scratch");
    const Geometry g = geometry(w, H, W);
    const int P = w.points(), A = w.alpha();
    const int64_t T = g.T;
    float* V = scratch;                                   // [P][T][cin]
    float* Mp = scratch + static_cast<int64_t>(P) * T * w.cin;   // [P][T][cout]
    const Isa isa = active_isa();
    ThreadPool& pool = current_pool();
    const int64_t tile_tasks = (T + kTilesPerTask - 1) / kTilesPerTask;

    pool.parallel_for(tile_tasks, [&](int64_t task, int) {
        thread_local ScratchBuffer work;
        float* wk = work.get<float>(static_cast<size_t>(2) * A * A * w.cin);
        const int64_t t0 = task * kTilesPerTask, t1 = std::min(T, t0 + kTilesPerTask);
        input_tiles(isa, w.m, in, H, W, w.cin, w.pad, g.tiles_x, T, t0, t1, V, wk);
    });

    const int64_t row_blocks = (T + kRowsPerGemmTask - 1) / kRowsPerGemmTask;
    pool.parallel_for(static_cast<int64_t>(P) * row_blocks, [&](int64_t task, int) {
        const int64_t p = task / row_blocks, r0 = task % row_blocks * kRowsPerGemmTask;
        const int64_t rows = std::min(kRowsPerGemmTask, T - r0);
        gemm_packed_serial(rows, V + (p * T + r0) * w.cin, w.cin, w.u[static_cast<size_t>(p)],
                           Mp + (p * T + r0) * w.cout, w.cout);
    });

    const float* bias = w.bias.empty() ? nullptr : w.bias.data();
    pool.parallel_for(tile_tasks, [&](int64_t task, int) {
        thread_local ScratchBuffer work;
        float* wk = work.get<float>((static_cast<size_t>(A) * w.m + 1) * w.cout);
        const int64_t t0 = task * kTilesPerTask, t1 = std::min(T, t0 + kTilesPerTask);
        output_tiles(isa, w.m, Mp, g.Ho, g.Wo, w.cout, g.tiles_x, T, t0, t1, bias, residual, relu, out, wk);
    });
}

}  // namespace exot
