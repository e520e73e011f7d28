#include "kernels/gemm/gemm_substitute.h"

#include <atomic>

namespace exot {
namespace {
std::atomic<const GemmSubstitute*> g_substitute{nullptr};
}  // namespace

void set_gemm_substitute(const GemmSubstitute* s) { g_substitute.store(s, std::memory_order_release); }

const GemmSubstitute* gemm_substitute() { return g_substitute.load(std::memory_order_acquire); }

}  // namespace exot
