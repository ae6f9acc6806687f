#pragma once
// The byte SGM recursion of sgm_kernels.hpp on registers of 32 or 64 bytes (private to the
// stereo module). The SSE2 kernel's intrinsics stay 16 bytes wide even in the AVX2 and AVX-512
// copies of the call tree (core/simd.hpp), so these are written with GCC's generic vectors
// instead: GCC lowers them to the widest registers of the function they are inlined into — one
// zmm in the AVX-512 copy, one ymm in AVX2's. The caller picks the width from simd_level(), so a
// width is only run where its registers exist. Every operation is exact integer arithmetic on
// the values the SSE2 kernel computes (its saturating add is written as a min and an add that
// cannot wrap), so every width writes the same bytes (tests/stereo/simd_test.cpp).

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "diastereo/core/simd.hpp"

// Only where the AVX2 / AVX-512 copies exist (GCC on x86-64): elsewhere simd_level() is the
// baseline, and no caller would pick a wide kernel.
#ifdef DIASTEREO_SIMD_DISPATCH
#include <immintrin.h>
#endif

namespace diastereo::stereo::kernels {

#ifdef DIASTEREO_SIMD_DISPATCH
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
    // The lanes' minimum: the register's 16-byte quarters folded with SSE2, then halved within
    // one (through a copy: taking the address of low[r] itself would keep the whole array, and
    // the loop above with it, in memory).
    const Bytes lane_minima = low[r];
    __m128i quarter[kWidth / 16];
    std::memcpy(quarter, &lane_minima, sizeof quarter);
    __m128i m = quarter[0];
    for (int i = 1; i < kWidth / 16; ++i) m = _mm_min_epu8(m, quarter[i]);
    m = _mm_min_epu8(m, _mm_srli_si128(m, 8));
    m = _mm_min_epu8(m, _mm_srli_si128(m, 4));
    m = _mm_min_epu8(m, _mm_srli_si128(m, 2));
    m = _mm_min_epu8(m, _mm_srli_si128(m, 1));
    lowest[r] = static_cast<std::int16_t>(_mm_cvtsi128_si32(m) & 0xff);
  }
  return n;
}

// The first slot of v[0 … span) holding `value` (span when none), as kernels::first_slot_of,
// 64 bytes a compare: the pass argmins of the confidence. Generic vectors have no movemask, so
// these are written with the intrinsics of their own instruction set: GCC inlines them into the
// AVX-512 (AVX2) copy of the call tree and leaves a call, never taken, in the others. They look
// at every block, from the last to the first, and keep the earliest hit with a conditional
// move: where the minimum lies is random, so a loop that stops at the first hit mispredicts its
// exit once a vector.
// The bytes of the block at b equal to `value`, among its first `lanes` (the others are not
// read).
__attribute__((target("avx512f,avx512bw"))) inline std::uint64_t equal_bytes_avx512(
    const std::uint8_t* v, int b, std::uint8_t value, std::uint64_t lanes) {
  const __m512i target = _mm512_set1_epi8(static_cast<char>(value));
  return _mm512_mask_cmpeq_epi8_mask(lanes, _mm512_maskz_loadu_epi8(lanes, v + b), target);
}

__attribute__((target("avx512f,avx512bw"))) inline std::uint16_t first_slot_of_avx512(
    const std::uint8_t* v, std::int16_t value, int span) {
  const auto byte = static_cast<std::uint8_t>(value);
  int found = span;
  int b = span / 64 * 64;
  if (b < span) {
    const std::uint64_t hit = equal_bytes_avx512(v, b, byte, ~0ull >> (64 - (span - b)));
    found = hit ? b + __builtin_ctzll(hit) : found;
  }
  for (b -= 64; b >= 0; b -= 64) {
    const std::uint64_t hit = equal_bytes_avx512(v, b, byte, ~0ull);
    found = hit ? b + __builtin_ctzll(hit) : found;
  }
  return static_cast<std::uint16_t>(found);
}

// The smallest of the 32 non-negative 16-bit lanes (SSE4.1's PHMINPOSUW on the last eight).
__attribute__((target("avx512f,avx512bw"))) inline std::int16_t lowest_lane_avx512(__m512i v) {
  // Masked extractions: GCC 12 warns about the plain ones' undefined source operand.
  const __m256i half = _mm256_min_epu16(_mm512_maskz_extracti64x4_epi64(0xff, v, 0),
                                        _mm512_maskz_extracti64x4_epi64(0xff, v, 1));
  const __m128i quarter =
      _mm_min_epu16(_mm256_castsi256_si128(half), _mm256_extracti128_si256(half, 1));
  return static_cast<std::int16_t>(_mm_cvtsi128_si32(_mm_minpos_epu16(quarter)) & 0xffff);
}

// One block of winner_avx512 (a function: lambdas do not inherit the target).
__attribute__((target("avx512f,avx512bw"))) inline void winner_step(__m512i x, int b,
                                                                    __m512i& first, __m512i& second,
                                                                    __m512i& at) {
  const __mmask32 lower = _mm512_cmplt_epi16_mask(x, first);
  second = _mm512_mask_mov_epi16(_mm512_min_epi16(second, x), lower, first);
  first = _mm512_mask_mov_epi16(first, lower, x);
  at = _mm512_mask_mov_epi16(at, lower, _mm512_set1_epi16(static_cast<std::int16_t>(b)));
}

struct ScoreWinner {
  std::int16_t best;       // the lowest score
  int slot;                // its first slot
  std::int16_t runner_up;  // the lowest outside slots slot − 1 … slot + 1 (`none`: no slot)
};

// The selection's winner among the non-negative 16-bit scores v[0 … count), in one pass, 32
// slots a register. Every lane keeps its lowest score, the block where it first occurs and its
// second lowest (the lowest of the lane's other slots). The three excluded slots lie in three
// different lanes, so a lane's best outside them is its lowest unless its first lowest is the
// excluded slot, and then its second. Three passes (the lowest, its slot, the runner-up with two
// ranges around the winner) were a third of the selection.
__attribute__((target("avx512f,avx512bw"))) inline ScoreWinner winner_avx512(const std::int16_t* v,
                                                                             int count,
                                                                             std::int16_t none) {
  alignas(64) static constexpr std::int16_t kLane[32] = {0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  10,
                                                         11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21,
                                                         22, 23, 24, 25, 26, 27, 28, 29, 30, 31};
  const __m512i fill = _mm512_set1_epi16(none);
  __m512i first = fill, second = fill, at = _mm512_setzero_si512();
  int b = 0;
  for (; b + 32 <= count; b += 32) winner_step(_mm512_loadu_si512(v + b), b, first, second, at);
  if (b < count) {
    const auto tail = static_cast<__mmask32>((std::uint64_t{1} << (count - b)) - 1);
    winner_step(_mm512_mask_loadu_epi16(fill, tail, v + b), b, first, second, at);
  }
  ScoreWinner w;
  w.best = lowest_lane_avx512(first);
  const __m512i slots = _mm512_add_epi16(at, _mm512_load_si512(kLane));  // the lanes' first lows
  w.slot = lowest_lane_avx512(_mm512_mask_mov_epi16(
      fill, _mm512_cmpeq_epi16_mask(first, _mm512_set1_epi16(w.best)), slots));
  // Lanes whose first lowest is one of the excluded slots: slot − 1 ≤ s ≤ slot + 1.
  const __mmask32 excluded = _mm512_cmple_epu16_mask(
      _mm512_sub_epi16(slots, _mm512_set1_epi16(static_cast<std::int16_t>(w.slot - 1))),
      _mm512_set1_epi16(2));
  w.runner_up = lowest_lane_avx512(_mm512_mask_mov_epi16(first, excluded, second));
  return w;
}

__attribute__((target("avx2"))) inline std::uint16_t first_slot_of_avx2(const std::uint8_t* v,
                                                                        std::int16_t value,
                                                                        int span) {
  const __m256i target = _mm256_set1_epi8(static_cast<char>(value));
  int found = span;
  int b = span / 32 * 32;
  for (int k = span - 1; k >= b; --k)  // fewer than 32 slots
    found = v[k] == static_cast<std::uint8_t>(value) ? k : found;
  for (b -= 32; b >= 0; b -= 32) {
    const auto hit = static_cast<std::uint32_t>(_mm256_movemask_epi8(
        _mm256_cmpeq_epi8(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(v + b)), target)));
    found = hit ? b + __builtin_ctz(hit) : found;
  }
  return static_cast<std::uint16_t>(found);
}

// offer_to_right (sgm_kernels.hpp) 32 right pixels a register, in blocks aligned in memory:
// right pixel x + j of a block takes slot base − x − j. The blocks of consecutive left pixels
// are then the same 64 bytes, whose stores the next pixel's loads take straight from the
// store buffer; blocks that followed the slots (one element further each pixel) overlapped the
// previous pixel's stores by halves, and every load waited for them to reach the cache (a
// quarter of the selection). The lanes beyond the slots are masked. Each slot of one left
// pixel goes to its own right pixel, so ties keep the earlier left pixel, as there. Offers all
// `span` slots; `best` and `from` need 31 entries of slack on either side of the offers.
__attribute__((target("avx512f,avx512bw"))) inline int offer_to_right_avx512(const std::int16_t* s,
                                                                             int span, int base,
                                                                             std::int16_t xl,
                                                                             std::int16_t* best,
                                                                             std::int16_t* from) {
  alignas(64) static constexpr std::uint16_t kReversed[32] = {
      31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17, 16,
      15, 14, 13, 12, 11, 10, 9,  8,  7,  6,  5,  4,  3,  2,  1,  0};
  const __m512i reverse = _mm512_load_si512(kReversed);
  const __m512i who = _mm512_set1_epi16(xl);
  // Lanes lo … hi of a 32-lane mask.
  const auto lanes = [](int lo, int hi) {
    return static_cast<__mmask32>((std::uint64_t{2} << hi) - (std::uint64_t{1} << lo));
  };
  const int misalignment =
      static_cast<int>((reinterpret_cast<std::uintptr_t>(best) / sizeof(std::int16_t)) % 32);
  const int first = base - span + 1;  // the right pixel of the last slot
  for (int x = first - ((first + misalignment) % 32 + 32) % 32; x <= base; x += 32) {
    const int top = base - x;  // lane 0's slot; lane j's is top − j
    // Loaded lane i is slot top − 31 + i, which the reversal puts in lane 31 − i.
    const auto slots = reinterpret_cast<const std::int16_t*>(
        reinterpret_cast<std::uintptr_t>(s) + (static_cast<std::intptr_t>(top) - 31) * 2);
    const bool whole = top >= 31 && top < span;  // every lane has a slot: no masks to build
    const int j_lo = whole ? 0 : std::max(0, top - span + 1), j_hi = whole ? 31 : std::min(31, top);
    const __m512i loaded = whole ? _mm512_loadu_si512(slots)
                                 : _mm512_maskz_loadu_epi16(lanes(31 - j_hi, 31 - j_lo), slots);
    const __m512i v = _mm512_permutexvar_epi16(reverse, loaded);
    std::int16_t* b = best + x;
    const __m512i current = _mm512_load_si512(b);
    const __mmask32 better = whole ? _mm512_cmplt_epi16_mask(v, current)
                                   : _mm512_mask_cmplt_epi16_mask(lanes(j_lo, j_hi), v, current);
    _mm512_store_si512(b, _mm512_mask_mov_epi16(current, better, v));
    _mm512_mask_storeu_epi16(from + x, better, who);
  }
  return span;
}
#endif

}  // namespace diastereo::stereo::kernels
