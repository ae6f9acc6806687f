#pragma once
// Deterministic procedural noise: the same seed and coordinates give the same value on every
// machine and thread count, since values are pure functions of integer hashes (no RNG state).

#include <cmath>
#include <cstdint>

namespace diastereo::synth {

// SplitMix64 finaliser: a well-mixed 64-bit hash.
constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

constexpr std::uint64_t hash_combine(std::uint64_t seed, std::int64_t a, std::int64_t b = 0,
                                     std::int64_t c = 0) {
  return mix64(mix64(mix64(seed ^ static_cast<std::uint64_t>(a)) ^ static_cast<std::uint64_t>(b)) ^
               static_cast<std::uint64_t>(c));
}

// Uniform in [0, 1) from a hash.
constexpr double unit_from_hash(std::uint64_t h) {
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

// A small deterministic generator for layout decisions (sequential draws from one seed).
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(mix64(seed)) {}
  double uniform() { return unit_from_hash(next()); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int integer(int lo, int hi_inclusive) {
    return lo + static_cast<int>(uniform() * (hi_inclusive - lo + 1) * (1 - 1e-12));
  }
  bool chance(double p) { return uniform() < p; }
  double normal() {  // Box–Muller, one value per call
    const double u1 = std::max(uniform(), 1e-300), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  std::uint64_t next() { return state_ = mix64(state_); }

 private:
  std::uint64_t state_;
};

// Smooth value noise in [0, 1] with unit lattice spacing.
inline double value_noise(std::uint64_t seed, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double tx = x - fx, ty = y - fy;
  const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
  const auto v = [&](std::int64_t i, std::int64_t j) {
    return unit_from_hash(hash_combine(seed, i, j));
  };
  const double top = v(ix, iy) + sx * (v(ix + 1, iy) - v(ix, iy));
  const double bottom = v(ix, iy + 1) + sx * (v(ix + 1, iy + 1) - v(ix, iy + 1));
  return top + sy * (bottom - top);
}

// Fractal sum of octaves of value noise, in [0, 1]; `scale` is the largest feature size.
inline double fractal_noise(std::uint64_t seed, double x, double y, double scale, int octaves) {
  double sum = 0, amplitude = 1, norm = 0, frequency = 1.0 / scale;
  for (int o = 0; o < octaves; ++o) {
    sum += amplitude *
           value_noise(seed + static_cast<std::uint64_t>(o) * 7919, x * frequency, y * frequency);
    norm += amplitude;
    amplitude *= 0.5;
    frequency *= 2.0;
  }
  return sum / norm;
}

}  // namespace diastereo::synth
