// The avx2 variants of the elementwise, softmax, LayerNorm and pooling kernels: the loop
// bodies of ops_simd.h instantiated over VecAvx2.
#include "kernels/ops/x86/ops_simd.h"
#include "kernels/ops/x86/ops_x86.h"
#include "kernels/x86/vec_avx2.h"

namespace exot {
namespace x86 {
namespace avx2 {

using V = VecAvx2;

#include "kernels/ops/x86/ops_entry_points.inc"

}  // namespace avx2
}  // namespace x86
}  // namespace exot
