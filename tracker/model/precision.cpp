#include "tracker/model/precision.h"

#include <stdexcept>

#include "engine/cpu_features.h"
#include "kernels/conv/conv2d_bf16.h"
#include "kernels/gemm/gemm_bf16.h"
#include "tracker/model/layer_store.h"

namespace exot {

bool parse_precision(const std::string& s, Precision* out) {
    if (s == "fp32") { *out = Precision::FP32; return true; }
    if (s == "bf16") { *out = Precision::BF16; return true; }
    return false;
}

const char* precision_name(Precision p) { return p == Precision::BF16 ? "bf16" : "fp32"; }

void require_precision(Precision p) {
    if (p != Precision::BF16 || bf16_available()) return;
    const CpuFeatures& f = cpu_features();
    if (!f.avx512_bf16)
        throw std::runtime_error("precision bf16 needs AVX512_BF16 (vdpbf16ps), which this CPU does not have; "
                                 "use --precision fp32");
    throw std::runtime_error(std::string("precision bf16 needs the AVX-512 kernels, but the active ISA is ") +
                             isa_name(active_isa()) + " (EXOT_ISA or --isa); use --precision fp32");
}

void convert_to_bf16(LayerStore& store) {
    for (Conv2dLayer& c : store.convs) convert_to_bf16(c);
    for (PackedMatrix& m : store.matrices) convert_to_bf16(m);
}

}  // namespace exot
