#pragma once
// Run-time choice of the instruction set for the hot loops (census, costs, aggregation,
// selection). The library is built for the x86-64 baseline (SSE2), so that one binary runs
// everywhere; `with_simd` runs a piece of work through a copy of its whole call tree compiled
// for AVX2 or AVX-512 (GCC's target + flatten attributes: every call inlined, then vectorised
// for that target) when the CPU has it. The kernels are integer code and the floating-point
// code is built without contraction (-ffp-contract=off), so every level writes the same bytes
// (tests/stereo/simd_test.cpp). DIASTEREO_SIMD=sse2|avx2|avx512 caps the level (for
// comparisons and for CPUs that slow down on wide vectors); docs/architecture.md §6.

#include <optional>
#include <string>

namespace diastereo {

enum class SimdLevel { Baseline = 0, Avx2 = 1, Avx512 = 2 };

const char* to_string(SimdLevel level);  // "sse2", "avx2", "avx512"
// Error(Usage) for another name.
SimdLevel parse_simd_level(const std::string& name);

// What this CPU (and this build) can run.
SimdLevel detected_simd_level();
// The level with_simd uses: the detected one, capped by DIASTEREO_SIMD and by an override.
SimdLevel simd_level();
// Tests force a level (capped by the detected one); nullopt restores the default.
void set_simd_level_override(std::optional<SimdLevel> level);

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define DIASTEREO_SIMD_DISPATCH 1
template <class F>
__attribute__((target("avx512f,avx512bw,avx2,popcnt"), flatten)) void run_avx512(const F& f) {
  f();
}
template <class F>
__attribute__((target("avx2,popcnt"), flatten)) void run_avx2(const F& f) {
  f();
}
#endif
template <class F>
#if defined(__GNUC__)
__attribute__((flatten))
#endif
void run_baseline(const F& f) {
  f();
}

// Runs f() through the copy compiled for simd_level(). Call it inside parallel regions, around
// the per-thread work: OpenMP outlines the region into a function of its own.
template <class F>
void with_simd(const F& f) {
#ifdef DIASTEREO_SIMD_DISPATCH
  switch (simd_level()) {
    case SimdLevel::Avx512: return run_avx512(f);
    case SimdLevel::Avx2: return run_avx2(f);
    case SimdLevel::Baseline: break;
  }
#endif
  run_baseline(f);
}

}  // namespace diastereo
