#pragma once
// The innermost loops of the SGM recursion (private to the stereo module). The fused form
// below (all passes of a pixel in one loop over d, as OpenCV's SGBM does) is what GCC does not
// find by itself, so it is written with the compilers' generic vectors (GCC and clang
// `vector_size`) rather than one instruction set's intrinsics: the same source becomes 16-bit
// lanes of SSE2 in the baseline build and of AVX2 / AVX-512 in the copies core/simd.hpp
// compiles, so every level runs at its full width and computes the same bytes.

#include <algorithm>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace diastereo::stereo::kernels {

// L of a slot outside a neighbour's window: larger than any reachable L, small enough that
// adding P1 stays inside int16.
inline constexpr std::int16_t kUnreachable = 0x3fff;

#if defined(__GNUC__)
#define DIASTEREO_GENERIC_VECTORS 1
namespace vec {
// 16 and 8 lanes of int16: the 32-byte type is one AVX2 register, two SSE2 registers.
typedef std::int16_t I16x16 __attribute__((vector_size(32)));
typedef std::int16_t I16x8 __attribute__((vector_size(16)));
template <class V>
inline constexpr int kLanes = static_cast<int>(sizeof(V) / sizeof(std::int16_t));
template <class V>
struct Bytes;  // the uint8 vector with as many lanes as V
template <>
struct Bytes<I16x16> {
  typedef std::uint8_t type __attribute__((vector_size(16)));
};
template <>
struct Bytes<I16x8> {
  typedef std::uint8_t type __attribute__((vector_size(8)));
};

template <class V>
inline V load(const std::int16_t* p) {  // unaligned
  V v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
template <class V>
inline void store(std::int16_t* p, V v) {
  __builtin_memcpy(p, &v, sizeof v);
}
template <class V>
inline V load_widened(const std::uint8_t* p) {
  typename Bytes<V>::type b;
  __builtin_memcpy(&b, p, sizeof b);
  return __builtin_convertvector(b, V);
}
template <class V>
inline V splat(std::int16_t x) {
  return V{} + x;
}
template <class V>
inline V min(V a, V b) {
  return a < b ? a : b;
}
template <class V>
inline std::int16_t min_lane(V v) {
  std::int16_t m = v[0];
  for (int i = 1; i < kLanes<V>; ++i) m = std::min<std::int16_t>(m, v[i]);
  return m;
}
}  // namespace vec

// sgm_fused's loop over the slots [begin, end) (a multiple of V's lanes), lowering lowest[r].
// The additions cannot wrap: L ≤ max cost + P2 and Σ_r L_r < 2^15 (check_aggregation_options).
template <class V, int R>
inline int sgm_fused_blocks(int begin, int end, const std::int16_t* const* q,
                            const std::int16_t* q_min, const std::uint8_t* cost, std::int16_t p1,
                            std::int16_t p2, std::int16_t* const* out, std::int16_t* lowest,
                            std::int16_t* sum, bool accumulate) {
  constexpr int n = vec::kLanes<V>;
  const V near_penalty = vec::splat<V>(p1), jump_penalty = vec::splat<V>(p2);
  V base[R], low[R];
  for (int r = 0; r < R; ++r) {
    base[r] = vec::splat<V>(q_min[r]);
    low[r] = vec::splat<V>(kUnreachable);
  }
  int b = begin;
  for (; b + n <= end; b += n) {
    const V c = vec::load_widened<V>(cost + b);
    V total = accumulate ? vec::load<V>(sum + b) : V{};
    for (int r = 0; r < R; ++r) {
      const std::int16_t* qr = q[r] + b;
      const V near = vec::min(vec::load<V>(qr - 1), vec::load<V>(qr + 1)) + near_penalty;
      const V best = vec::min(vec::min(vec::load<V>(qr), near), base[r] + jump_penalty);
      const V v = c + (best - base[r]);
      vec::store(out[r] + b, v);
      low[r] = vec::min(low[r], v);
      total += v;
    }
    vec::store(sum + b, total);
  }
  for (int r = 0; r < R; ++r) lowest[r] = std::min(lowest[r], vec::min_lane(low[r]));
  return b;
}
#endif

// One pixel, R SGM passes that all have their neighbour: for every pass r and slot k
//   L_r(k) = C(k) + min(q_r(k), min(q_r(k − 1), q_r(k + 1)) + P1, q_min_r + P2) − q_min_r
// into out[r], lowest[r] = min_k L_r(k), and Σ_r L_r written into `sum` (accumulate = false)
// or added to it. q[r] points at slot 0 of the neighbour's L with valid guards at −1 and span;
// span is a multiple of 8.
template <int R>
inline void sgm_fused(const std::int16_t* const* q, const std::int16_t* q_min,
                      const std::uint8_t* cost, std::int16_t p1, std::int16_t p2, int span,
                      std::int16_t* const* out, std::int16_t* lowest, std::int16_t* sum,
                      bool accumulate) {
  for (int r = 0; r < R; ++r) lowest[r] = kUnreachable;
#if defined(DIASTEREO_GENERIC_VECTORS)
  const int done = sgm_fused_blocks<vec::I16x16, R>(0, span, q, q_min, cost, p1, p2, out, lowest,
                                                    sum, accumulate);
  sgm_fused_blocks<vec::I16x8, R>(done, span, q, q_min, cost, p1, p2, out, lowest, sum,
                                  accumulate);
#else
  for (int r = 0; r < R; ++r) {
    const std::int16_t* qr = q[r];
    const auto jump = static_cast<std::int16_t>(q_min[r] + p2);
    for (int k = 0; k < span; ++k) {
      const auto near = static_cast<std::int16_t>(std::min(qr[k - 1], qr[k + 1]) + p1);
      const std::int16_t best = std::min(std::min(qr[k], near), jump);
      const auto v = static_cast<std::int16_t>(cost[k] + best - q_min[r]);
      out[r][k] = v;
      lowest[r] = std::min(lowest[r], v);
      sum[k] = static_cast<std::int16_t>((accumulate || r > 0 ? sum[k] : 0) + v);
    }
  }
#endif
}

// The first slot of v[0 … span) holding `value` (which occurs: it is the minimum).
inline std::uint16_t first_slot_of(const std::int16_t* v, std::int16_t value, int span) {
#if defined(__SSE2__)
  const __m128i target = _mm_set1_epi16(value);
  for (int b = 0; b < span; b += 8) {
    const __m128i hit =
        _mm_cmpeq_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(v + b)), target);
    const int mask = _mm_movemask_epi8(hit);
    if (mask) return static_cast<std::uint16_t>(b + __builtin_ctz(mask) / 2);
  }
  return static_cast<std::uint16_t>(span);
#else
  for (int k = 0; k < span; ++k)
    if (v[k] == value) return static_cast<std::uint16_t>(k);
  return static_cast<std::uint16_t>(span);
#endif
}

}  // namespace diastereo::stereo::kernels

namespace diastereo::stereo::kernels {

// The right view's winner-take-all from the left view's scores, one left pixel at a time: slot
// k of left pixel xl (scores s[k], k < span, a multiple of 8) offers itself to right pixel
// base − k, base = xl − lo(xl). Each right pixel keeps the lowest offer (ties: the earliest
// left pixel) and who made it. `best` and `from` are indexed by right pixel and must have room
// for every base − k, inside the image or not. Scores of impossible slots must be int16 max.
inline void offer_to_right(const std::int16_t* s, int span, int base, std::int16_t xl,
                           std::int16_t* best, std::int16_t* from) {
#if defined(__SSE2__)
  const __m128i who = _mm_set1_epi16(xl);
  for (int k0 = 0; k0 < span; k0 += 8) {
    // Slots k0 … k0 + 7 go to right pixels base − k0 … base − k0 − 7: reversed, they are
    // eight consecutive right pixels starting at base − k0 − 7.
    __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s + k0));
    v = _mm_shuffle_epi32(_mm_shufflehi_epi16(_mm_shufflelo_epi16(v, 0x1b), 0x1b), 0x4e);
    std::int16_t* b = best + (base - k0 - 7);
    std::int16_t* f = from + (base - k0 - 7);
    const __m128i current = _mm_loadu_si128(reinterpret_cast<const __m128i*>(b));
    const __m128i better = _mm_cmplt_epi16(v, current);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(b), _mm_min_epi16(v, current));
    const __m128i owner = _mm_loadu_si128(reinterpret_cast<const __m128i*>(f));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(f),
                     _mm_or_si128(_mm_and_si128(better, who), _mm_andnot_si128(better, owner)));
  }
#else
  for (int k = 0; k < span; ++k)
    if (s[k] < best[base - k]) best[base - k] = s[k], from[base - k] = xl;
#endif
}

}  // namespace diastereo::stereo::kernels
