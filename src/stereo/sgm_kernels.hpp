#pragma once
// The innermost loops of the SGM recursion (private to the stereo module). On x86-64 they are
// written with SSE2 intrinsics — the architecture's baseline, so no -march — because the fused
// form below (all passes of a pixel in one loop over d, as OpenCV's SGBM does) is what GCC does
// not find by itself; elsewhere they are plain loops. Intrinsics keep their width in the AVX2
// and AVX-512 copies of the call tree (core/simd.hpp), so the byte kernel, the argmin search
// and the right view's offers run the slots they can on wider registers first
// (sgm_wide_kernels.hpp), when the caller says the CPU has them.

#include <algorithm>
#include <cstdint>
#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "sgm_wide_kernels.hpp"

namespace diastereo::stereo::kernels {

// L of a slot outside a neighbour's window: larger than any reachable L, small enough that
// adding P1 stays inside int16.
inline constexpr std::int16_t kUnreachable = 0x3fff;

// One pixel, R SGM passes that all have their neighbour: for every pass r and slot k
//   L_r(k) = C(k) + min(q_r(k), min(q_r(k − 1), q_r(k + 1)) + P1, q_min_r + P2) − q_min_r
// into out[r], lowest[r] = min_k L_r(k), and Σ_r L_r written into `sum` (accumulate = false)
// or added to it. q[r] points at slot 0 of the neighbour's L with valid guards at −1 and span;
// span is a multiple of 8. The additions into `sum` saturate (they cannot reach the limit
// with the checked P2, so this only makes the 16-bit arithmetic safe by construction).
template <int R>
inline void sgm_fused(const std::int16_t* const* q, const std::int16_t* q_min,
                      const std::uint8_t* cost, std::int16_t p1, std::int16_t p2, int span,
                      std::int16_t* const* out, std::int16_t* lowest, std::int16_t* sum,
                      bool accumulate) {
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  const __m128i near_penalty = _mm_set1_epi16(p1);
  __m128i base[R], jump[R], low[R];
  for (int r = 0; r < R; ++r) {
    base[r] = _mm_set1_epi16(q_min[r]);
    jump[r] = _mm_set1_epi16(static_cast<std::int16_t>(q_min[r] + p2));
    low[r] = _mm_set1_epi16(kUnreachable);
  }
  for (int b = 0; b < span; b += 8) {
    const __m128i c =
        _mm_unpacklo_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(cost + b)), zero);
    __m128i total = accumulate ? _mm_loadu_si128(reinterpret_cast<const __m128i*>(sum + b)) : zero;
    for (int r = 0; r < R; ++r) {
      const std::int16_t* qr = q[r] + b;
      const __m128i same = _mm_loadu_si128(reinterpret_cast<const __m128i*>(qr));
      const __m128i below = _mm_loadu_si128(reinterpret_cast<const __m128i*>(qr - 1));
      const __m128i above = _mm_loadu_si128(reinterpret_cast<const __m128i*>(qr + 1));
      const __m128i near = _mm_adds_epi16(_mm_min_epi16(below, above), near_penalty);
      const __m128i best = _mm_min_epi16(_mm_min_epi16(same, near), jump[r]);
      const __m128i v = _mm_add_epi16(c, _mm_sub_epi16(best, base[r]));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out[r] + b), v);
      low[r] = _mm_min_epi16(low[r], v);
      total = _mm_adds_epi16(total, v);
    }
    _mm_storeu_si128(reinterpret_cast<__m128i*>(sum + b), total);
  }
  for (int r = 0; r < R; ++r) {
    __m128i m = _mm_min_epi16(low[r], _mm_shuffle_epi32(low[r], 0x4e));
    m = _mm_min_epi16(m, _mm_shuffle_epi32(m, 0xb1));
    m = _mm_min_epi16(m, _mm_shufflelo_epi16(m, 0xb1));
    lowest[r] = static_cast<std::int16_t>(_mm_extract_epi16(m, 0));
  }
#else
  for (int r = 0; r < R; ++r) {
    const std::int16_t* qr = q[r];
    const auto jump = static_cast<std::int16_t>(q_min[r] + p2);
    std::int16_t low = kUnreachable;
    for (int k = 0; k < span; ++k) {
      const auto near = static_cast<std::int16_t>(std::min(qr[k - 1], qr[k + 1]) + p1);
      const std::int16_t best = std::min(std::min(qr[k], near), jump);
      const auto v = static_cast<std::int16_t>(cost[k] + best - q_min[r]);
      out[r][k] = v;
      low = std::min(low, v);
      const int s = (accumulate || r > 0 ? sum[k] : 0) + v;
      sum[k] = static_cast<std::int16_t>(std::min(s, 32767));
    }
    lowest[r] = low;
  }
#endif
}

// The same with L stored in bytes (every L ≤ max cost + P2 ≤ 254, checked by the caller, so
// the results are those of the 16-bit kernel bit for bit): 16 slots per SSE2 register instead
// of 8, and half the line-buffer traffic. The guards hold 255. A span that is not a multiple
// of 16 ends with one 8-slot block. `wide` (32 or 64, 0: none) runs the slots it can on
// registers of that many bytes first (sgm_wide_kernels.hpp); the caller passes a width the CPU
// has. The sums are 16-bit, or bytes (T = std::uint8_t) where the caller knows that the R
// passes, and what `sum` holds with `accumulate`, add up to at most 255.
template <int R, class T>
inline void sgm_fused(const std::uint8_t* const* q, const std::int16_t* q_min,
                      const std::uint8_t* cost, std::int16_t p1, std::int16_t p2, int span,
                      std::uint8_t* const* out, std::int16_t* lowest, T* sum, bool accumulate,
                      int wide) {
  constexpr bool kByteSums = std::is_same_v<T, std::uint8_t>;
  int start = 0;
  std::int16_t wide_low[R];
  for (int r = 0; r < R; ++r) wide_low[r] = 255;
#ifdef DIASTEREO_WIDE_KERNELS
  if (wide == 64)
    start = sgm_fused_wide<Wide64, R>(q, q_min, cost, p1, p2, span, out, wide_low, sum, accumulate);
  else if (wide == 32)
    start = sgm_fused_wide<Wide32, R>(q, q_min, cost, p1, p2, span, out, wide_low, sum, accumulate);
#else
  (void)wide;
#endif
  if (start == span) {  // every slot done wide: the 16-byte kernel's set-up would be a tenth of
    for (int r = 0; r < R; ++r) lowest[r] = wide_low[r];  // the pixel's time, for nothing
    return;
  }
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  const __m128i near_penalty = _mm_set1_epi8(static_cast<char>(std::min<int>(p1, 255)));
  __m128i base[R], jump[R], low[R];
  for (int r = 0; r < R; ++r) {
    base[r] = _mm_set1_epi8(static_cast<char>(q_min[r]));
    jump[r] = _mm_set1_epi8(static_cast<char>(q_min[r] + p2));
    low[r] = _mm_set1_epi8(static_cast<char>(0xff));
  }
  // One block of 16 slots (or 8, `half`: loads of 8 bytes, whose upper lanes are zero and kept
  // out of the minimum and the stores).
  const auto block = [&](int b, bool half) {
    const auto load = [half](const std::uint8_t* p) {
      return half ? _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p))
                  : _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
    };
    const __m128i upper = half ? _mm_set_epi32(-1, -1, 0, 0) : zero;
    const __m128i c = load(cost + b);
    __m128i total_lo = zero, total_hi = zero;
    if constexpr (kByteSums) {
      if (accumulate) total_lo = load(reinterpret_cast<const std::uint8_t*>(sum) + b);
    } else {
      if (accumulate) total_lo = _mm_loadu_si128(reinterpret_cast<const __m128i*>(sum + b));
      if (accumulate && !half)
        total_hi = _mm_loadu_si128(reinterpret_cast<const __m128i*>(sum + b + 8));
    }
    for (int r = 0; r < R; ++r) {
      const std::uint8_t* qr = q[r] + b;
      const __m128i same = load(qr), below = load(qr - 1), above = load(qr + 1);
      const __m128i near = _mm_adds_epu8(_mm_min_epu8(below, above), near_penalty);
      const __m128i best = _mm_min_epu8(_mm_min_epu8(same, near), jump[r]);
      const __m128i v = _mm_add_epi8(c, _mm_sub_epi8(best, base[r]));
      if (half)
        _mm_storel_epi64(reinterpret_cast<__m128i*>(out[r] + b), v);
      else
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out[r] + b), v);
      low[r] = _mm_min_epu8(low[r], _mm_or_si128(v, upper));
      if constexpr (kByteSums) {
        total_lo = _mm_add_epi8(total_lo, v);
      } else {
        total_lo = _mm_adds_epi16(total_lo, _mm_unpacklo_epi8(v, zero));
        total_hi = _mm_adds_epi16(total_hi, _mm_unpackhi_epi8(v, zero));
      }
    }
    if constexpr (kByteSums) {
      if (half)
        _mm_storel_epi64(reinterpret_cast<__m128i*>(sum + b), total_lo);
      else
        _mm_storeu_si128(reinterpret_cast<__m128i*>(sum + b), total_lo);
    } else {
      _mm_storeu_si128(reinterpret_cast<__m128i*>(sum + b), total_lo);
      if (!half) _mm_storeu_si128(reinterpret_cast<__m128i*>(sum + b + 8), total_hi);
    }
  };
  int b = start;
  for (; b + 16 <= span; b += 16) block(b, false);
  if (b < span) block(b, true);
  for (int r = 0; r < R; ++r) {
    __m128i m = _mm_min_epu8(low[r], _mm_srli_si128(low[r], 8));
    m = _mm_min_epu8(m, _mm_srli_si128(m, 4));
    m = _mm_min_epu8(m, _mm_srli_si128(m, 2));
    m = _mm_min_epu8(m, _mm_srli_si128(m, 1));
    lowest[r] = std::min(static_cast<std::int16_t>(_mm_cvtsi128_si32(m) & 0xff), wide_low[r]);
  }
#else
  for (int r = 0; r < R; ++r) {
    const std::uint8_t* qr = q[r];
    const int jump = q_min[r] + p2;
    int low = wide_low[r];
    for (int k = start; k < span; ++k) {
      const int near = std::min(qr[k - 1], qr[k + 1]) + p1;
      const int best = std::min(std::min<int>(qr[k], near), jump);
      const int v = cost[k] + best - q_min[r];
      out[r][k] = static_cast<std::uint8_t>(v);
      low = std::min(low, v);
      const int s = (accumulate || r > 0 ? sum[k] : 0) + v;
      sum[k] = static_cast<T>(std::min(s, kByteSums ? 255 : 32767));
    }
    lowest[r] = static_cast<std::int16_t>(low);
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

inline std::uint16_t first_slot_of(const std::uint8_t* v, std::int16_t value, int span) {
#if defined(__SSE2__)
  const __m128i target = _mm_set1_epi8(static_cast<char>(value));
  int b = 0;
  for (; b + 16 <= span; b += 16) {
    const __m128i hit =
        _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(v + b)), target);
    const int mask = _mm_movemask_epi8(hit);
    if (mask) return static_cast<std::uint16_t>(b + __builtin_ctz(mask));
  }
  if (b < span) {
    const __m128i hit =
        _mm_cmpeq_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(v + b)), target);
    const int mask = _mm_movemask_epi8(hit) & 0xff;
    if (mask) return static_cast<std::uint16_t>(b + __builtin_ctz(mask));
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
// `start` (a multiple of 8): the slots before it are already offered.
inline void offer_to_right(const std::int16_t* s, int span, int base, std::int16_t xl,
                           std::int16_t* best, std::int16_t* from, int start = 0) {
#if defined(__SSE2__)
  const __m128i who = _mm_set1_epi16(xl);
  for (int k0 = start; k0 < span; k0 += 8) {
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
  for (int k = start; k < span; ++k)
    if (s[k] < best[base - k]) best[base - k] = s[k], from[base - k] = xl;
#endif
}

}  // namespace diastereo::stereo::kernels
