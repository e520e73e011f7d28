// The entry points of ops_x86.h for one ISA: the loop bodies of ops_simd.h instantiated over
// the vector type V. Included once by each ops_<isa>.cpp, inside its ISA's namespace, after
// `using V = ...;` -- so every variant has the same entry points and each is compiled only
// with its own ISA's flags (a header of inline functions shared across flags could not be).
void exp_values(const float* x, float* out, int64_t n) { x86::exp_values<V>(x, out, n); }
void add(const float* a, const float* b, float* out, int64_t n) { add_values<V>(a, b, out, n); }
void relu(const float* x, float* out, int64_t n) { relu_values<V>(x, out, n); }
void sigmoid(const float* x, float* out, int64_t n) { sigmoid_values<V>(x, out, n); }

void scale_rows(int64_t rows, int64_t C, const float* x, const float* row_scale, float* out) {
    for (int64_t r = 0; r < rows; ++r) scale_row<V>(C, x + r * C, row_scale[r], out + r * C);
}

void softmax_rows(int64_t rows, int64_t n, const float* x, float* out) {
    for (int64_t r = 0; r < rows; ++r) softmax_row<V>(x + r * n, out + r * n, n);
}

void layer_norm_rows(int64_t rows, int64_t C, const float* x, const float* residual, const float* gamma,
                     const float* beta, float eps, float* out) {
    for (int64_t r = 0; r < rows; ++r)
        layer_norm_row<V>(C, x + r * C, residual ? residual + r * C : nullptr, gamma, beta, eps, out + r * C);
}

void max_pool_rows(const float* in, int H, int W, int C, int k, int stride, int pad, int OW, int oh_begin,
                   int oh_end, float* out) {
    x86::max_pool_rows<V>(in, H, W, C, k, stride, pad, OW, oh_begin, oh_end, out);
}

void avg_pool_channels(const float* in, int64_t pixels, int C, int c_begin, int c_end, float* out) {
    x86::avg_pool_channels<V>(in, pixels, C, c_begin, c_end, out);
}
