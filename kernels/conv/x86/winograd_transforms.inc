// The Winograd tile transforms (winograd.h), written once as plain loops over channels and
// included by each ISA's file inside its own namespace, so each copy is vectorised with that
// file's flags only (the portable copy in winograd.cpp is the reference build of the same code).
// Channels are innermost everywhere (NHWC), so every loop below is a channel-vector loop;
// zero coefficients are skipped outside it.
//
// Tile t = (ty, tx) of an m x m output block reads the alpha x alpha input window starting at
// (ty * m - pad, tx * m - pad), alpha = m + 2, zero outside the image.

// The transform matrices of F(2,3) and F(4,3) (Lavin & Gray's choice of points 0, +-1, +-2):
// B^T (alpha x alpha), A^T (m x alpha). G (the weight side) is in winograd.cpp.
template <int M>
struct WinoMatrices;
template <>
struct WinoMatrices<2> {
    static constexpr int A = 4;
    static constexpr float BT[4][4] = {{1, 0, -1, 0}, {0, 1, 1, 0}, {0, -1, 1, 0}, {0, 1, 0, -1}};
    static constexpr float AT[2][4] = {{1, 1, 1, 0}, {0, 1, -1, -1}};
};
template <>
struct WinoMatrices<4> {
    static constexpr int A = 6;
    static constexpr float BT[6][6] = {{4, 0, -5, 0, 1, 0},  {0, -4, -4, 1, 1, 0}, {0, 4, -4, -1, 1, 0},
                                       {0, -2, -1, 2, 1, 0}, {0, 2, -1, -2, 1, 0}, {0, 4, 0, -5, 0, 1}};
    static constexpr float AT[4][6] = {
        {1, 1, 1, 1, 1, 0}, {0, 1, -1, 2, -2, 0}, {0, 1, 1, 4, 4, 0}, {0, 1, -1, 8, -8, 1}};
};

// V[(p * T + t) * C + c] = (B^T d B)[p] for tiles [t0, t1); work holds 2 * alpha^2 * C floats.
template <int M>
void wino_input_tiles(const float* in, int H, int W, int C, int pad, int tiles_x, int64_t T, int64_t t0, int64_t t1,
                      float* V, float* work) {
    using Mx = WinoMatrices<M>;
    constexpr int A = Mx::A;
    float* d = work;                               // [A][A][C] the input window
    float* r = work + static_cast<int64_t>(A) * A * C;   // [A][A][C] B^T d
    for (int64_t t = t0; t < t1; ++t) {
        const int y0 = static_cast<int>(t / tiles_x) * M - pad, x0 = static_cast<int>(t % tiles_x) * M - pad;
        for (int i = 0; i < A; ++i)
            for (int j = 0; j < A; ++j) {
                float* dst = d + (i * A + j) * C;
                const int y = y0 + i, x = x0 + j;
                if (y < 0 || y >= H || x < 0 || x >= W) {
                    for (int c = 0; c < C; ++c) dst[c] = 0.f;
                } else {
                    const float* src = in + (static_cast<int64_t>(y) * W + x) * C;
                    for (int c = 0; c < C; ++c) dst[c] = src[c];
                }
            }
        // r[i][j] = sum_k BT[i][k] d[k][j]
        for (int i = 0; i < A; ++i)
            for (int j = 0; j < A; ++j) {
                float* o = r + (i * A + j) * C;
                for (int c = 0; c < C; ++c) o[c] = 0.f;
                for (int k = 0; k < A; ++k) {
                    const float b = Mx::BT[i][k];
                    if (b == 0.f) continue;
                    const float* s = d + (k * A + j) * C;
                    for (int c = 0; c < C; ++c) o[c] += b * s[c];
                }
            }
        // V[i][j] = sum_k r[i][k] BT[j][k]
        for (int i = 0; i < A; ++i)
            for (int j = 0; j < A; ++j) {
                float* o = V + ((static_cast<int64_t>(i) * A + j) * T + t) * C;
                for (int c = 0; c < C; ++c) o[c] = 0.f;
                for (int k = 0; k < A; ++k) {
                    const float b = Mx::BT[j][k];
                    if (b == 0.f) continue;
                    const float* s = r + (i * A + k) * C;
                    for (int c = 0; c < C; ++c) o[c] += b * s[c];
                }
            }
    }
}

// out = relu(A^T Mp A + bias + residual) for tiles [t0, t1), only the pixels inside the
// Ho x Wo output; Mp[(p * T + t) * N + n]. The residual is
// read before the same pixel is written, so it may be out itself. work holds (alpha * M + 1) * N floats.
template <int M>
void wino_output_tiles(const float* Mp, int Ho, int Wo, int N, int tiles_x, int64_t T, int64_t t0, int64_t t1,
                       const float* bias, const float* residual, bool relu, float* out, float* work) {
    using Mx = WinoMatrices<M>;
    constexpr int A = Mx::A;
    float* r = work;   // [M][A][N] A^T m
    float* row = work + static_cast<int64_t>(M) * A * N;   // [N] one output pixel
    for (int64_t t = t0; t < t1; ++t) {
        const int y0 = static_cast<int>(t / tiles_x) * M, x0 = static_cast<int>(t % tiles_x) * M;
        for (int i = 0; i < M; ++i)
            for (int j = 0; j < A; ++j) {
                float* o = r + (i * A + j) * N;
                for (int n = 0; n < N; ++n) o[n] = 0.f;
                for (int k = 0; k < A; ++k) {
                    const float a = Mx::AT[i][k];
                    if (a == 0.f) continue;
                    const float* s = Mp + ((static_cast<int64_t>(k) * A + j) * T + t) * N;
                    for (int n = 0; n < N; ++n) o[n] += a * s[n];
                }
            }
        for (int i = 0; i < M; ++i) {
            const int y = y0 + i;
            if (y >= Ho) break;
            for (int j = 0; j < M; ++j) {
                const int x = x0 + j;
                if (x >= Wo) break;
                const int64_t px = (static_cast<int64_t>(y) * Wo + x) * N;
                float* o = out + px;
                const float* res = residual ? residual + px : nullptr;
                const float* s0 = r + (i * A) * N;
                for (int n = 0; n < N; ++n) row[n] = 0.f;
                for (int k = 0; k < A; ++k) {
                    const float a = Mx::AT[j][k];
                    if (a == 0.f) continue;
                    const float* s = s0 + k * N;
                    for (int n = 0; n < N; ++n) row[n] += a * s[n];
                }
                if (bias)
                    for (int n = 0; n < N; ++n) row[n] += bias[n];
                if (res)
                    for (int n = 0; n < N; ++n) row[n] += res[n];
                if (relu)
                    for (int n = 0; n < N; ++n) row[n] = row[n] > 0.f ? row[n] : 0.f;
                for (int n = 0; n < N; ++n) o[n] = row[n];
            }
        }
    }
}

// The entry points (as declared in winograd_x86.h).
void winograd_input_tiles(int m, const float* in, int H, int W, int C, int pad, int tiles_x, int64_t T, int64_t t0,
                          int64_t t1, float* V, float* work) {
    if (m == 2) wino_input_tiles<2>(in, H, W, C, pad, tiles_x, T, t0, t1, V, work);
    else wino_input_tiles<4>(in, H, W, C, pad, tiles_x, T, t0, t1, V, work);
}

void winograd_output_tiles(int m, const float* Mp, int Ho, int Wo, int N, int tiles_x, int64_t T, int64_t t0,
                           int64_t t1, const float* bias, const float* residual, bool relu, float* out, float* work) {
    if (m == 2) wino_output_tiles<2>(Mp, Ho, Wo, N, tiles_x, T, t0, t1, bias, residual, relu, out, work);
    else wino_output_tiles<4>(Mp, Ho, Wo, N, tiles_x, T, t0, t1, bias, residual, relu, out, work);
}
