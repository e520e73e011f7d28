// Winograd convolution for 3x3 stride-1 kernels (F(m x m, 3 x 3), m = 4 or 2): each m x m block
// of output pixels comes from an (m+2) x (m+2) input tile through
//   Y = A^T [ (G g G^T) (.) (B^T d B) ] A,
// and the elementwise product over the (m+2)^2 transform points, summed over input channels,
// is one GEMM per point: V_p [tiles, cin] x U_p [cin, cout] -> M_p [tiles, cout], run by our
// GEMM driver and microkernels (fp32 or bf16 panels, as the layer's weights are). F(4,3) does
// 36 products per 16 outputs instead of 144 (4x fewer), F(2,3) 16 per 4 (2.25x fewer).
//
// Rounding: the transforms add and scale fp32 values (F(4,3)'s largest coefficients are 8 in
// A^T and 5 in B^T), so the result differs from the direct sum by more than reordering does:
// about 1e-6 relative for F(2,3), 1e-5 to 1e-4 of the output scale for F(4,3) (measured in
// tests/kernels/test_winograd.cpp). That is why `--precision fp32`, the parity mode, keeps the
// direct convolution and Winograd is its own precision (fp32-fast, bf16-fast; precision.h).
//
// Work order (three passes over the pool, each task writing disjoint outputs, so the result
// does not depend on the split): input transform by tile ranges into V (scratch), the GEMMs by
// (point, row block), the output transform with bias, residual and relu by tile ranges.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "kernels/gemm/gemm.h"

namespace exot {

struct Conv2dShape;
struct Conv2dLayer;

struct WinogradConv {
    int m = 4;               // output tile edge: 4 (F(4,3)) or 2 (F(2,3))
    int cin = 0, cout = 0, pad = 0;
    std::vector<PackedMatrix> u;   // [(m+2)^2] transformed weights, each B = U_p [cin, cout]
    std::vector<float> bias;       // [cout] or empty (batch norm folded in)
    int alpha() const { return m + 2; }
    int points() const { return alpha() * alpha(); }
};

// 3x3, stride 1 (any padding): the shapes Winograd handles.
bool winograd_fits(const Conv2dShape& s);

// From OIHW weights (scaled per output channel by scale when given) and bias.
std::shared_ptr<WinogradConv> make_winograd(const Conv2dShape& s, const float* w_oihw, const float* bias_or_null,
                                            const float* scale_or_null, int m);
// From a prepared fp32 layer (either K order, batch norm folded or not); the layer is unchanged.
std::shared_ptr<WinogradConv> make_winograd(const Conv2dLayer& c, int m);

// Switches the transformed weights to bf16 (the products then run on vdpbf16ps).
void convert_to_bf16(WinogradConv& w);

size_t winograd_scratch_floats(const WinogradConv& w, int H, int W);

// in [H, W, cin] -> out [Ho, Wo, cout]; residual [Ho*Wo, cout] or null (may be out itself),
// added before the relu. scratch: winograd_scratch_floats(w, H, W) floats.
void winograd_conv_nhwc(const WinogradConv& w, const float* in, int H, int W, float* out, const float* residual,
                        bool relu, float* scratch);

}  // namespace exot
