// The Winograd tile transforms compiled with the AVX2 flags (see winograd_transforms.inc).
#include "kernels/conv/x86/winograd_x86.h"

namespace exot {
namespace x86 {
namespace avx2 {
#include "kernels/conv/x86/winograd_transforms.inc"
}  // namespace avx2
}  // namespace x86
}  // namespace exot
