// The machine's fp32 FMA peak, measured rather than looked up: a register-only loop of
// independent fused multiply-adds per thread (no memory traffic), so the benchmark can state
// each node's GFLOP/s as a fraction of what this very machine can do, in the same run.
#pragma once

#include "engine/cpu_features.h"

namespace exot {

// GFLOP/s (2 flops per FMA lane) of `threads` threads running the loop for about `seconds`
// with the given ISA's widest FMA (Scalar measures the portable loop the compiler emits).
// Returns 0 if the CPU lacks the ISA.
double measure_fma_peak_gflops(Isa isa, int threads, double seconds = 0.2);
// The same for AVX512_BF16's vdpbf16ps (4 flops per fp32 lane): the peak of --precision bf16.
// Returns 0 without AVX512_BF16.
double measure_bf16_dot_peak_gflops(int threads, double seconds = 0.2);
// GOP/s (2 ops per int8 multiply-add) of the int8 kernels' instruction at a level: vpdpbusd zmm
// (Avx512, needs AVX512_VNNI), {vex} vpdpbusd ymm (AvxVnni), vpmaddubsw + vpmaddwd (Avx2); the
// peak of --precision int8 there. Returns 0 if the CPU lacks it (and for Scalar).
double measure_int8_peak_gops(Isa level, int threads, double seconds = 0.2);

namespace x86 {
// Each runs `iters` iterations of a fixed block of independent FMAs and returns the flops done.
double fma_loop_avx512(long iters);
double fma_loop_avx2(long iters);
double bf16_dot_loop_avx512(long iters);
double int8_dot_loop_avx512(long iters);
double int8_dot_loop_avxvnni(long iters);
double int8_madd_loop_avx2(long iters);
}  // namespace x86

}  // namespace exot
