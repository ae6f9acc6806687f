#pragma once
// The byte SGM recursion of sgm_kernels.hpp on registers of 32 or 64 bytes (private to the
// stereo module). The SSE2 kernel's intrinsics stay 16 bytes wide even in the AVX2 and AVX-512
// copies of the call tree (core/simd.hpp), so these are written with GCC's generic vectors
// instead: GCC lowers them to the widest registers of the function they are inlined into — one
// zmm in the AVX-512 copy, one ymm in AVX2's. The caller picks the width from simd_level(), so a
// width is only run where its registers exist. Every operation is exact integer arithmetic on
// the values the SSE2 kernel computes (its saturating add is written as a min and an add that
// cannot wrap), so every width writes the same bytes (tests/stereo/simd_test.cpp).

#include <cstdint>
#include <cstring>
#include <type_traits>

namespace diastereo::stereo::kernels {

#if defined(__GNUC__) && defined(__x86_64__)
#define DIASTEREO_WIDE_KERNELS 1

struct Wide32 {
  typedef std::uint8_t Bytes __attribute__((vector_size(32)));
  typedef std::int16_t Shorts __attribute__((vector_size(64)));
};
struct Wide64 {
  typedef std::uint8_t Bytes __attribute__((vector_size(64)));
  typedef std::int16_t Shorts __attribute__((vector_size(128)));
};

// One pixel, R byte SGM passes (sgm_fused's contract) over the slots [0, n) with n the largest
// multiple of the width not above span; returns n. lowest[r] = min of L_r over those slots (255
// when n = 0). The caller completes [n, span) with the 16-byte kernel.
template <class V, int R, class T>
inline int sgm_fused_wide(const std::uint8_t* const* q, const std::int16_t* q_min,
                          const std::uint8_t* cost, std::int16_t p1, std::int16_t p2, int span,
                          std::uint8_t* const* out, std::int16_t* lowest, T* sum, bool accumulate) {
  using Bytes = typename V::Bytes;
  // The sums' vector: bytes, or 16-bit lanes, one per byte of L.
  using Sums = std::conditional_t<std::is_same_v<T, std::uint8_t>, Bytes, typename V::Shorts>;
  constexpr int kWidth = sizeof(Bytes);
  const int n = span / kWidth * kWidth;
  const auto load = [](const std::uint8_t* p) {
    Bytes v;
    std::memcpy(&v, p, sizeof v);
    return v;
  };
  const auto splat = [](int value) {
    Bytes v;
    std::memset(&v, value, sizeof v);
    return v;
  };
  const auto lower = [](Bytes a, Bytes b) { return a < b ? a : b; };
  const int p1_byte = p1 < 255 ? p1 : 255;
  // adds_epu8(x, P1) = min(x, 255 − P1) + P1: the sum can no longer wrap.
  const Bytes near_cap = splat(255 - p1_byte), near_penalty = splat(p1_byte);
  Bytes base[R], jump[R], low[R];
  for (int r = 0; r < R; ++r) {
    base[r] = splat(q_min[r] & 0xff);
    jump[r] = splat((q_min[r] + p2) & 0xff);
    low[r] = splat(255);
  }
  for (int b = 0; b < n; b += kWidth) {
    const Bytes c = load(cost + b);
    Sums total = Sums{};
    if (accumulate) std::memcpy(&total, sum + b, sizeof total);
    for (int r = 0; r < R; ++r) {
      const std::uint8_t* qr = q[r] + b;
      const Bytes near = lower(lower(load(qr - 1), load(qr + 1)), near_cap) + near_penalty;
      const Bytes best = lower(lower(load(qr), near), jump[r]);
      const Bytes v = c + (best - base[r]);
      std::memcpy(out[r] + b, &v, sizeof v);
      low[r] = lower(low[r], v);
      total += __builtin_convertvector(v, Sums);
    }
    std::memcpy(sum + b, &total, sizeof total);
  }
  for (int r = 0; r < R; ++r) {
    // Halving the vector through memory: the compiler keeps it in registers where it can.
    std::uint8_t lanes[kWidth];
    std::memcpy(lanes, &low[r], sizeof lanes);
    int m = 255;
    for (int i = 0; i < kWidth; ++i) m = lanes[i] < m ? lanes[i] : m;
    lowest[r] = static_cast<std::int16_t>(m);
  }
  return n;
}
#endif

}  // namespace diastereo::stereo::kernels
