#include "engine/cpu_features.h"

#include <cpuid.h>

#include <atomic>
#include <cstdlib>
#include <sstream>

namespace exot {
namespace {

CpuFeatures probe() {
    CpuFeatures f;
    unsigned a, b, c, d;
    if (!__get_cpuid(1, &a, &b, &c, &d)) return f;
    const bool osxsave = (c >> 27) & 1;
    f.fma = (c >> 12) & 1;
    if (osxsave) {
        unsigned lo, hi;
        __asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
        f.os_saves_ymm = (lo & 0x6) == 0x6;
        f.os_saves_zmm = (lo & 0xE6) == 0xE6;
    }
    if (__get_cpuid_max(0, nullptr) < 7) return f;
    __cpuid_count(7, 0, a, b, c, d);
    f.avx2 = ((b >> 5) & 1) && f.os_saves_ymm;
    f.fma = f.fma && f.os_saves_ymm;
    const bool z = f.os_saves_zmm;
    f.avx512f = ((b >> 16) & 1) && z;
    f.avx512dq = ((b >> 17) & 1) && z;
    f.avx512bw = ((b >> 30) & 1) && z;
    f.avx512vl = ((b >> 31) & 1) && z;
    f.avx512_vnni = ((c >> 11) & 1) && z;
    __cpuid_count(7, 1, a, b, c, d);
    f.avx512_bf16 = ((a >> 5) & 1) && z;
    f.avx_vnni = ((a >> 4) & 1) && f.avx2;
    return f;
}

Isa env_limit() {
    const char* e = std::getenv("EXOT_ISA");
    Isa isa;
    if (e && *e && parse_isa(e, &isa)) return isa;
    return Isa::Avx512;
}

std::atomic<int> g_limit{-1};

}  // namespace

const CpuFeatures& cpu_features() {
    static const CpuFeatures f = probe();
    return f;
}

Isa best_supported_isa() {
    const CpuFeatures& f = cpu_features();
    if (f.avx512f && f.avx512bw && f.avx512vl && f.avx512dq && f.fma) return Isa::Avx512;
    if (f.avx2 && f.fma) return Isa::Avx2;
    return Isa::Scalar;
}

bool isa_supported(Isa isa) {
    if (isa == Isa::AvxVnni) return best_supported_isa() != Isa::Scalar && cpu_features().avx_vnni;
    return static_cast<int>(isa) <= static_cast<int>(best_supported_isa());
}

Isa active_isa_level() {
    int lim = g_limit.load(std::memory_order_relaxed);
    if (lim < 0) {
        lim = static_cast<int>(env_limit());
        // An EXOT_ISA=avxvnni on a CPU without AVX-VNNI is AVX2 (set_isa_limit refuses it).
        if (static_cast<Isa>(lim) == Isa::AvxVnni && !isa_supported(Isa::AvxVnni)) lim = static_cast<int>(Isa::Avx2);
        g_limit.store(lim, std::memory_order_relaxed);
    }
    const int best = static_cast<int>(best_supported_isa());
    return static_cast<Isa>(lim < best ? lim : best);
}

Isa active_isa() {
    const Isa level = active_isa_level();
    return level == Isa::AvxVnni ? Isa::Avx2 : level;
}

bool set_isa_limit(Isa isa) {
    if (!isa_supported(isa)) return false;
    g_limit.store(static_cast<int>(isa), std::memory_order_relaxed);
    return true;
}

bool parse_isa(const std::string& s, Isa* out) {
    if (s == "scalar" || s == "portable") { *out = Isa::Scalar; return true; }
    if (s == "avx2") { *out = Isa::Avx2; return true; }
    if (s == "avxvnni") { *out = Isa::AvxVnni; return true; }
    if (s == "avx512") { *out = Isa::Avx512; return true; }
    return false;
}

const char* isa_name(Isa isa) {
    switch (isa) {
        case Isa::Avx512: return "avx512";
        case Isa::AvxVnni: return "avxvnni";
        case Isa::Avx2: return "avx2";
        default: return "scalar";
    }
}

bool bf16_available() { return active_isa() == Isa::Avx512 && cpu_features().avx512_bf16; }

std::string describe_cpu() {
    const CpuFeatures& f = cpu_features();
    auto yn = [](bool b) { return b ? "yes" : "no"; };
    std::ostringstream o;
    o << "avx2+fma:     " << yn(f.avx2 && f.fma) << "\n"
      << "avx512f:      " << yn(f.avx512f) << "\n"
      << "avx512bw:     " << yn(f.avx512bw) << "\n"
      << "avx512vl:     " << yn(f.avx512vl) << "\n"
      << "avx512dq:     " << yn(f.avx512dq) << "\n"
      << "avx512_bf16:  " << yn(f.avx512_bf16) << "\n"
      << "avx512_vnni:  " << yn(f.avx512_vnni) << "\n"
      << "avx_vnni:     " << yn(f.avx_vnni) << "\n"
      << "best isa:     " << isa_name(best_supported_isa()) << "\n"
      << "active isa:   " << isa_name(active_isa_level()) << "  (EXOT_ISA=scalar|avx2|avxvnni|avx512 lowers it)\n";
    return o.str();
}

}  // namespace exot
