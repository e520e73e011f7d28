// CPU feature probe and the instruction-set choice every SIMD kernel dispatches on.
#pragma once

#include <string>

namespace exot {

// What the processor (and the OS, for the wider register state) supports.
struct CpuFeatures {
    bool avx2 = false;
    bool fma = false;
    bool avx512f = false;
    bool avx512bw = false;
    bool avx512vl = false;
    bool avx512dq = false;
    bool avx512_bf16 = false;
    bool avx512_vnni = false;
    bool os_saves_zmm = false;   // XCR0 has the opmask/ZMM state bits
    bool os_saves_ymm = false;   // XCR0 has the SSE/AVX state bits
};

// Kernel families, from slowest to fastest. A kernel picks the best one it has
// that is <= active_isa().
enum class Isa { Scalar = 0, Avx2 = 1, Avx512 = 2 };

const CpuFeatures& cpu_features();

// The best ISA the CPU supports, lowered by the EXOT_ISA environment variable
// (scalar | avx2 | avx512) or by set_isa_limit(); never above what the CPU has.
Isa active_isa();
Isa best_supported_isa();
// Lowers (or restores) the ISA used by kernels; returns false when the CPU lacks it.
bool set_isa_limit(Isa isa);
bool parse_isa(const std::string& s, Isa* out);
const char* isa_name(Isa isa);

// AVX512_BF16 usable (AVX-512 active and the CPU has the dot-product instructions).
bool bf16_available();

std::string describe_cpu();

}  // namespace exot
