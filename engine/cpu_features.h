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
    bool avx_vnni = false;       // the 256-bit VEX vpdpbusd (Alder Lake and later clients)
    bool os_saves_zmm = false;   // XCR0 has the opmask/ZMM state bits
    bool os_saves_ymm = false;   // XCR0 has the SSE/AVX state bits
};

// Instruction-set levels, from slowest to fastest. A kernel picks the best one it has that is
// <= active_isa(). AvxVnni is AVX2 plus the 256-bit AVX-VNNI dot products and no AVX-512: only
// the int8 GEMM has kernels for it, so active_isa() reports it as Avx2 (every other kernel runs
// its AVX2 body there) and active_isa_level() tells it apart.
enum class Isa { Scalar = 0, Avx2 = 1, AvxVnni = 2, Avx512 = 3 };

const CpuFeatures& cpu_features();

// The best ISA the CPU supports, lowered by the EXOT_ISA environment variable
// (scalar | avx2 | avxvnni | avx512) or by set_isa_limit(); never above what the CPU has.
// Never AvxVnni (reported as Avx2, see above).
Isa active_isa();
// The same, with AvxVnni told apart: the level the int8 kernels are chosen by.
Isa active_isa_level();
// Avx512, Avx2 or Scalar (the best vector family; AVX-VNNI is asked with isa_supported).
Isa best_supported_isa();
// Whether this CPU can run kernels of that level (AvxVnni: AVX2 + AVX-VNNI).
bool isa_supported(Isa isa);
// Lowers (or restores) the ISA used by kernels; returns false when the CPU lacks it.
bool set_isa_limit(Isa isa);
bool parse_isa(const std::string& s, Isa* out);
const char* isa_name(Isa isa);

// AVX512_BF16 usable (AVX-512 active and the CPU has the dot-product instructions).
bool bf16_available();

std::string describe_cpu();

}  // namespace exot
