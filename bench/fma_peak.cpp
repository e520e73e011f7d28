#include "bench/fma_peak.h"

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

namespace exot {
namespace {

double scalar_loop(long iters) {
    float acc[8] = {0, 1e-3f, 2e-3f, 3e-3f, 4e-3f, 5e-3f, 6e-3f, 7e-3f};
    for (long it = 0; it < iters; ++it)
        for (float& a : acc) a = a * 0.999999f + 1e-7f;
    volatile float sink = acc[0] + acc[7];
    (void)sink;
    return double(iters) * 8 * 2;
}

// GFLOP/s of `threads` threads each running `loop` for about `seconds`.
double measure_loop_gflops(double (*loop)(long), int threads, double seconds) {
    using clock = std::chrono::steady_clock;
    // Calibrate the iteration count on one thread, then run all threads together.
    long iters = 1 << 16;
    for (;;) {
        const auto t0 = clock::now();
        loop(iters);
        const double s = std::chrono::duration<double>(clock::now() - t0).count();
        if (s > seconds / 4 || iters > (1L << 40)) {
            iters = static_cast<long>(double(iters) * seconds / s);
            break;
        }
        iters *= 4;
    }
    std::vector<double> flops(static_cast<size_t>(threads), 0);
    std::atomic<int> ready{0};
    std::vector<std::thread> pool;
    const auto t0 = clock::now();
    for (int t = 0; t < threads; ++t)
        pool.emplace_back([&, t] {
            ready.fetch_add(1);
            while (ready.load() < threads) {
            }
            flops[static_cast<size_t>(t)] = loop(iters);
        });
    for (auto& th : pool) th.join();
    const double s = std::chrono::duration<double>(clock::now() - t0).count();
    double total = 0;
    for (double f : flops) total += f;
    return total / s / 1e9;
}

}  // namespace

double measure_fma_peak_gflops(Isa isa, int threads, double seconds) {
    if (!isa_supported(isa)) return 0;
    switch (isa) {
        case Isa::Avx512: return measure_loop_gflops(&x86::fma_loop_avx512, threads, seconds);
        case Isa::Avx2: return measure_loop_gflops(&x86::fma_loop_avx2, threads, seconds);
        default: return measure_loop_gflops(&scalar_loop, threads, seconds);
    }
}

double measure_bf16_dot_peak_gflops(int threads, double seconds) {
    if (!bf16_available()) return 0;
    return measure_loop_gflops(&x86::bf16_dot_loop_avx512, threads, seconds);
}

double measure_int8_peak_gops(Isa level, int threads, double seconds) {
    if (!isa_supported(level)) return 0;
    switch (level) {
        case Isa::Avx512:
            return cpu_features().avx512_vnni ? measure_loop_gflops(&x86::int8_dot_loop_avx512, threads, seconds) : 0;
        case Isa::AvxVnni: return measure_loop_gflops(&x86::int8_dot_loop_avxvnni, threads, seconds);
        case Isa::Avx2: return measure_loop_gflops(&x86::int8_madd_loop_avx2, threads, seconds);
        default: return 0;
    }
}

}  // namespace exot
