#include "bench/openblas_baseline.h"

#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>
#include <tuple>
#include <vector>

#include "engine/scratch.h"
#include "engine/thread_pool.h"
#include "kernels/conv/im2col.h"

#if EXOT_HAVE_OPENBLAS
#include <cblas.h>
#endif

namespace exot {

#if EXOT_HAVE_OPENBLAS
namespace {

// Packed weight matrices copied back to row-major [K, N], keyed by their panel storage.
std::mutex g_unpacked_mu;
std::map<std::tuple<const float*, int64_t, int64_t>, std::vector<float>> g_unpacked;

const float* unpacked(const PackedMatrix& B) {
    const int64_t K = B.k(), N = B.n();
    // A matrix converted to reduced precision has no fp32 panels left.
    if (K > 0 && N > 0 && B.panel(0) == nullptr) throw std::runtime_error("the OpenBLAS baseline needs fp32 weights");
    std::lock_guard<std::mutex> lk(g_unpacked_mu);
    std::vector<float>& m = g_unpacked[{B.panel(0), K, N}];
    if (m.empty()) {
        m.resize(static_cast<size_t>(K * N));
        const int w = B.panel_width();
        for (int64_t j = 0; j < B.num_panels(); ++j) {
            const float* p = B.panel(j);
            const int64_t cols = std::min<int64_t>(w, N - j * w);
            for (int64_t k = 0; k < K; ++k)
                std::memcpy(&m[static_cast<size_t>(k * N + j * w)], p + k * w, static_cast<size_t>(cols) * sizeof(float));
        }
    }
    return m.data();
}

// This thread's column matrix, grown on demand (warm-up) and then reused.
float* scratch(size_t floats) {
    thread_local ScratchBuffer buf;
    return buf.get<float>(floats);
}

// The epilogue as GemmEpilogue defines it: + bias, (* post_scale + post_shift), + residual,
// relu; a residual that is C itself was already added by the product (beta = 1).
void epilogue(int64_t M, int64_t N, float* C, int64_t ldc, const float* bias, const float* scale,
              const float* shift, const float* residual, int64_t ldr, bool relu) {
    if (!bias && !scale && !residual && !relu) return;
    parallel_range(M, std::max<int64_t>(1, 16384 / std::max<int64_t>(1, N)), [&](int64_t m0, int64_t m1) {
        for (int64_t m = m0; m < m1; ++m) {
            float* c = C + m * ldc;
            const float* r = residual ? residual + m * ldr : nullptr;
            for (int64_t n = 0; n < N; ++n) {
                float v = c[n];
                if (bias) v += bias[n];
                if (scale) v = v * scale[n] + shift[n];
                if (r) v += r[n];
                if (relu) v = v > 0.f ? v : 0.f;
                c[n] = v;
            }
        }
    });
}

void sgemm_kn(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, float* C, int64_t ldc,
              float beta) {
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, static_cast<blasint>(M), static_cast<blasint>(N),
                static_cast<blasint>(K), 1.f, A, static_cast<blasint>(lda), B, static_cast<blasint>(N), beta, C,
                static_cast<blasint>(ldc));
}

void baseline_gemm_packed(int64_t M, const float* A, int64_t lda, const PackedMatrix& B, float* C, int64_t ldc,
                          const GemmEpilogue& ep) {
    if (M == 0 || B.n() == 0) return;
    const int64_t N = B.n(), K = B.k();
    const bool residual_in_place = ep.residual == C;
    if (K == 0) {
        for (int64_t m = 0; m < M; ++m)
            if (!residual_in_place) std::memset(C + m * ldc, 0, static_cast<size_t>(N) * sizeof(float));
    } else {
        sgemm_kn(M, N, K, A, lda, unpacked(B), C, ldc, residual_in_place ? 1.f : 0.f);
    }
    epilogue(M, N, C, ldc, ep.bias, ep.post_scale, ep.post_shift, residual_in_place ? nullptr : ep.residual, ep.ldr,
             ep.relu);
}

void baseline_gemm(int64_t M, int64_t N, int64_t K, const float* A, int64_t lda, const float* B, int64_t ldb,
                   bool trans_b, float* C, int64_t ldc, float alpha, float beta) {
    if (M == 0 || N == 0) return;
    if (K == 0 || alpha == 0.f) {   // C = beta * C; beta == 0 must not read C
        for (int64_t m = 0; m < M; ++m)
            for (int64_t n = 0; n < N; ++n) C[m * ldc + n] = beta != 0.f ? beta * C[m * ldc + n] : 0.f;
        return;
    }
    cblas_sgemm(CblasRowMajor, CblasNoTrans, trans_b ? CblasTrans : CblasNoTrans, static_cast<blasint>(M),
                static_cast<blasint>(N), static_cast<blasint>(K), alpha, A, static_cast<blasint>(lda), B,
                static_cast<blasint>(ldb), beta, C, static_cast<blasint>(ldc));
}

void baseline_conv2d(const Conv2dLayer& c, const float* in, int H, int W, float* out, const float* residual,
                     bool relu, float* /*scratch: the baseline keeps its own*/) {
    const Conv2dShape& s = c.s;
    // The im2col column order must match the one the weights were reordered to (c.cblock).
    const Im2colGeometry g{H, W, s.cin, s.kh, s.kw, s.stride, s.pad,
                           conv_out_size(H, s.kh, s.stride, s.pad), conv_out_size(W, s.kw, s.stride, s.pad), c.cblock};
    const int64_t M = static_cast<int64_t>(g.Ho) * g.Wo, N = s.cout, K = g.cols();
    const float* A = in;
    if (s.kh == 1 && s.kw == 1 && s.pad == 0) {
        if (s.stride != 1) {
            float* cols = scratch(static_cast<size_t>(M * K));
            gather_strided_pixels(g, in, cols);
            A = cols;
        }
    } else {
        float* cols = scratch(static_cast<size_t>(M * K));
        im2col_nhwc(g, in, cols);
        A = cols;
    }
    const float* Bkn = unpacked(c.w);
    const float* bias = c.bias.empty() ? nullptr : c.bias.data();
    if (c.bias_row) {   // row 0 of the packed matrix is the bias (see Conv2dLayer)
        bias = Bkn;
        Bkn += N;
    }
    const bool bn = !c.bn_scale.empty();
    const bool residual_in_place = residual == out;
    sgemm_kn(M, N, K, A, K, Bkn, out, N, residual_in_place ? 1.f : 0.f);
    epilogue(M, N, out, N, bias, bn ? c.bn_scale.data() : nullptr, bn ? c.bn_shift.data() : nullptr,
             residual_in_place ? nullptr : residual, N, relu);
}

// The baseline makes no promise that a convolution may write over its residual.
bool baseline_residual_may_be_output(const Conv2dLayer&, int, int) { return false; }

const GemmKernelSet kOpenBlas{&baseline_gemm_packed, &baseline_gemm, &baseline_conv2d, &baseline_residual_may_be_output};
bool g_alive = false;   // one baseline at a time (the OpenBLAS thread count is process-wide)

}  // namespace

bool openblas_baseline_available() { return true; }

ScopedOpenBlasBaseline::ScopedOpenBlasBaseline(int threads) {
    if (g_alive) throw std::runtime_error("an OpenBLAS baseline already exists");
    g_alive = true;
    openblas_set_num_threads(threads);
}

ScopedOpenBlasBaseline::~ScopedOpenBlasBaseline() {
    std::lock_guard<std::mutex> lk(g_unpacked_mu);
    g_unpacked.clear();
    g_alive = false;
}

const GemmKernelSet& ScopedOpenBlasBaseline::kernels() const { return kOpenBlas; }

std::string ScopedOpenBlasBaseline::description() const {
    std::string config = openblas_get_config();
    while (!config.empty() && config.back() == ' ') config.pop_back();
    return config + "; core " + openblas_get_corename() + ", " + std::to_string(openblas_get_num_threads()) +
           " threads";
}

#else

bool openblas_baseline_available() { return false; }

ScopedOpenBlasBaseline::ScopedOpenBlasBaseline(int) {
    throw std::runtime_error("this build has no OpenBLAS: the baseline path is unavailable");
}
ScopedOpenBlasBaseline::~ScopedOpenBlasBaseline() = default;
std::string ScopedOpenBlasBaseline::description() const { return "unavailable"; }
const GemmKernelSet& ScopedOpenBlasBaseline::kernels() const { return our_gemm_kernels(); }

#endif

}  // namespace exot
