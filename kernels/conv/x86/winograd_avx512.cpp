// The Winograd tile transforms compiled with the AVX512 flags (see winograd_transforms.inc).
#include "kernels/conv/x86/winograd_x86.h"

namespace exot {
namespace x86 {
namespace avx512 {
#include "kernels/conv/x86/winograd_transforms.inc"
}  // namespace avx512
}  // namespace x86
}  // namespace exot
