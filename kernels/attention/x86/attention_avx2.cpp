// The avx2 variant of the fused attention kernel: attention_simd.h over VecAvx2.
#include "kernels/attention/x86/attention_simd.h"
#include "kernels/ops/x86/ops_x86.h"
#include "kernels/x86/vec_avx2.h"

namespace exot {
namespace x86 {
namespace avx2 {

using V = VecAvx2;

int attention_tile_rows() { return AttentionTile<V>::M; }
size_t attention_scratch_floats(const AttentionArgs& a) { return x86::attention_scratch_floats<V>(a); }
size_t attention_packed_head_floats(const AttentionArgs& a) { return x86::attention_packed_head_floats<V>(a); }
void attention_pack_head(const AttentionArgs& a, int head, float* dst) { x86::attention_pack_head<V>(a, head, dst); }
void attention_tile(const AttentionArgs& a, int head, int64_t row0, float* scratch) {
    x86::attention_tile<V>(a, head, row0, scratch);
}
void attention_row(const AttentionArgs& a, int head, int64_t row, float* scratch) {
    x86::attention_row<V>(a, head, row, scratch);
}

}  // namespace avx2
}  // namespace x86
}  // namespace exot
