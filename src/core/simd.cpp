#include "diastereo/core/simd.hpp"

#include <atomic>
#include <cstdlib>

#include "diastereo/core/error.hpp"

namespace diastereo {
namespace {

std::atomic<int> override_level{-1};

SimdLevel from_environment(SimdLevel detected) {
  const char* text = std::getenv("DIASTEREO_SIMD");
  if (!text || !*text) return detected;
  try {
    const SimdLevel wanted = parse_simd_level(text);
    return wanted < detected ? wanted : detected;
  } catch (const Error&) {
    return detected;  // an unknown name changes nothing (the level is a speed choice only)
  }
}

}  // namespace

const char* to_string(SimdLevel level) {
  switch (level) {
    case SimdLevel::Avx512: return "avx512";
    case SimdLevel::Avx2: return "avx2";
    case SimdLevel::Baseline: break;
  }
  return "sse2";
}

SimdLevel parse_simd_level(const std::string& name) {
  if (name == "sse2" || name == "baseline") return SimdLevel::Baseline;
  if (name == "avx2") return SimdLevel::Avx2;
  if (name == "avx512") return SimdLevel::Avx512;
  throw_usage_error("unknown instruction set '", name, "': expected sse2, avx2 or avx512");
}

SimdLevel detected_simd_level() {
#ifdef DIASTEREO_SIMD_DISPATCH
  static const SimdLevel level = [] {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw"))
      return SimdLevel::Avx512;
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("popcnt")) return SimdLevel::Avx2;
    return SimdLevel::Baseline;
  }();
  return level;
#else
  return SimdLevel::Baseline;
#endif
}

SimdLevel simd_level() {
  static const SimdLevel configured = from_environment(detected_simd_level());
  const int forced = override_level.load(std::memory_order_relaxed);
  if (forced >= 0 && forced < static_cast<int>(configured)) return static_cast<SimdLevel>(forced);
  return configured;
}

void set_simd_level_override(std::optional<SimdLevel> level) {
  override_level.store(level ? static_cast<int>(*level) : -1, std::memory_order_relaxed);
}

}  // namespace diastereo
