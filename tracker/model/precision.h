// The arithmetic the network's weights are prepared for: fp32 (the default, the parity mode that
// reproduces PyTorch's rounding), bf16 (weights held in bfloat16, activations rounded to bf16 as
// each GEMM stages them, sums and everything outside the GEMMs in fp32; needs AVX512_BF16) or
// int8 (convolution and linear weights quantised per output channel after the batch norms are
// folded, activations quantised per row at run time, int32 sums dequantised in the GEMM's
// epilogue; attention's two products on the int8 GEMM around an fp32 softmax; the softmax,
// layer norm, soft-argmax, the OOD head's linear layers and ODIN input gradient, the backbone's
// projections and the exit decision stay fp32; kernels for AVX512_VNNI, AVX-VNNI, AVX2 and a
// portable one).
// The -fast variants run the 3x3 stride-1 convolutions as Winograd (kernels/conv/winograd.h):
// fp32-fast with F(4,3) (about 1e-5 of the output scale from the direct sum, so not the parity
// mode), bf16-fast with F(2,3) (F(4,3) amplifies bf16's rounding to several percent).
#pragma once

#include <string>

namespace exot {

struct LayerStore;

enum class Precision { FP32, BF16, FP32_FAST, BF16_FAST, INT8 };

// "fp32", "bf16", "fp32-fast", "bf16-fast", "int8".
bool parse_precision(const std::string& s, Precision* out);
const char* precision_name(Precision p);
// Whether p holds its weights in bf16 (and needs AVX512_BF16).
bool precision_is_bf16(Precision p);
// The Winograd output tile of p's 3x3 stride-1 convolutions: 4, 2, or 0 for direct convolution.
int precision_winograd_tile(Precision p);

// Attaches Winograd weights (tile m) to every 3x3 stride-1 convolution of the store that takes
// them (use_winograd, kernels/conv/conv2d.h); before any bf16 conversion.
void use_winograd(LayerStore& store, int m);

// Throws std::runtime_error with the reason when this CPU (and the active ISA) cannot run p,
// naming the ISA and what the CPU lacks.
void require_precision(Precision p);

// Switches every convolution and packed matrix of the store to bf16 (after the model is built,
// before any graph runs). The input-gradient convolutions of the ODIN step stay fp32: only the
// sign of the gradient is used, and bf16 would flip the sign of its small components.
void convert_to_bf16(LayerStore& store);
// The same to int8 (the ODIN input gradient keeps its own fp32 weights, as with bf16), except
// the convolutions in store.int8_keeps_fp32: the backbone's shortcut projections and its
// projection to the transformer (load_backbone). ExotWeights::load converts the store before
// the OOD head is added, then only the head's convolutions (convert_ood_head_convs_to_int8).
void convert_to_int8(LayerStore& store);

}  // namespace exot
