#include "tracker/model/precision.h"

#include <cstdlib>
#include <stdexcept>

#include "engine/cpu_features.h"
#include "kernels/conv/conv2d_bf16.h"
#include "kernels/conv/conv2d_int8.h"
#include "kernels/gemm/gemm_bf16.h"
#include "kernels/gemm/gemm_int8.h"
#include "tracker/model/layer_store.h"

namespace exot {

bool parse_precision(const std::string& s, Precision* out) {
    for (Precision p : {Precision::FP32, Precision::BF16, Precision::FP32_FAST, Precision::BF16_FAST, Precision::INT8})
        if (s == precision_name(p)) {
            *out = p;
            return true;
        }
    return false;
}

const char* precision_name(Precision p) {
    switch (p) {
        case Precision::BF16: return "bf16";
        case Precision::FP32_FAST: return "fp32-fast";
        case Precision::BF16_FAST: return "bf16-fast";
        case Precision::INT8: return "int8";
        case Precision::FP32: break;
    }
    return "fp32";
}

bool precision_is_bf16(Precision p) { return p == Precision::BF16 || p == Precision::BF16_FAST; }

int precision_winograd_tile(Precision p) {
    return p == Precision::FP32_FAST ? 4 : p == Precision::BF16_FAST ? 2 : 0;
}

void use_winograd(LayerStore& store, int m) {
    for (Conv2dLayer& c : store.convs) use_winograd(c, m);
}

namespace {

void require_int8() {
    const CpuFeatures& f = cpu_features();
    const Isa level = active_isa_level();
    if (level == Isa::Avx512 && !f.avx512_vnni)
        throw std::runtime_error("precision int8 at isa avx512 needs AVX512_VNNI (vpdpbusd), which this CPU does not "
                                 "have; use --isa avxvnni or avx2 (EXOT_ISA), or --precision fp32");
    // EXOT_ISA=avxvnni on a CPU without AVX-VNNI runs the AVX2 kernels: refused here rather than
    // measured as something else.
    const char* e = std::getenv("EXOT_ISA");
    if (e && std::string(e) == "avxvnni" && !isa_supported(Isa::AvxVnni))
        throw std::runtime_error("precision int8 at isa avxvnni needs AVX-VNNI (256-bit vpdpbusd), which this CPU "
                                 "does not have; use EXOT_ISA=avx2");
}

}  // namespace

void require_precision(Precision p) {
    if (p == Precision::INT8) return require_int8();
    if (!precision_is_bf16(p) || bf16_available()) return;
    const CpuFeatures& f = cpu_features();
    if (!f.avx512_bf16)
        throw std::runtime_error(std::string("precision ") + precision_name(p) +
                                 " needs AVX512_BF16 (vdpbf16ps), which this CPU does not have; use --precision fp32");
    throw std::runtime_error(std::string("precision ") + precision_name(p) +
                             " needs the AVX-512 kernels, but the active ISA is " + isa_name(active_isa_level()) +
                             " (EXOT_ISA or --isa); use --precision fp32");
}

void convert_to_bf16(LayerStore& store) {
    for (Conv2dLayer& c : store.convs) convert_to_bf16(c);
    for (PackedMatrix& m : store.matrices) convert_to_bf16(m);
}

void convert_to_int8(LayerStore& store) {
    for (Conv2dLayer& c : store.convs)
        if (!store.int8_keeps_fp32.count(&c)) convert_to_int8(c);
    for (PackedMatrix& m : store.matrices) convert_to_int8(m);
}

}  // namespace exot
