#include "diastereo/stereo/cost_volume.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "diastereo/core/error.hpp"
#include "diastereo/core/simd.hpp"

#ifdef DIASTEREO_SIMD_DISPATCH
#include <immintrin.h>
#endif

namespace diastereo::stereo {

int padded_span(int window_width) {
  return (window_width + kSlotAlign - 1) / kSlotAlign * kSlotAlign;
}

DisparityWindows uniform_windows(int width, int height, int d_min, int d_max) {
  if (d_min > d_max)
    throw_usage_error("disparity range [", d_min, ", ", d_max, "] is empty: give MIN <= MAX");
  DisparityWindows w;
  w.width = width, w.height = height;
  w.d_min = d_min, w.d_max = d_max;
  w.span = padded_span(d_max - d_min + 1);
  w.uniform = true;
  const std::size_t n = static_cast<std::size_t>(width) * height;
  w.lo.assign(n, d_min);
  w.hi.assign(n, d_max);
  return w;
}

DisparityWindows windows_from_bounds(const ImageF& min, const ImageF& max, int fallback_min,
                                     int fallback_max) {
  if (min.width() != max.width() || min.height() != max.height())
    throw_input_error("disparity bounds rasters differ in size: ", min.width(), "x", min.height(),
                      " and ", max.width(), "x", max.height(), "; give both at the rectified size");
  DisparityWindows w = uniform_windows(min.width(), min.height(), fallback_min, fallback_max);
  w.uniform = false;
  int widest = 1;
  int lowest = std::numeric_limits<int>::max(), highest = std::numeric_limits<int>::min();
  for (int y = 0; y < w.height; ++y)
    for (int x = 0; x < w.width; ++x) {
      const float a = min(x, y), b = max(x, y);
      const std::size_t i = w.index(x, y);
      if (std::isfinite(a) && std::isfinite(b)) {
        if (a > b)
          throw_input_error("disparity bounds: min ", a, " > max ", b, " at pixel (", x, ", ", y,
                            "); the min raster must not exceed the max raster");
        w.lo[i] = static_cast<int>(std::floor(a));
        w.hi[i] = static_cast<int>(std::ceil(b));
      }
      widest = std::max(widest, w.hi[i] - w.lo[i] + 1);
      lowest = std::min(lowest, w.lo[i]);
      highest = std::max(highest, w.hi[i]);
    }
  w.d_min = lowest, w.d_max = highest;
  w.span = padded_span(widest);
  return w;
}

namespace {

// Bit count of a 32- or 64-bit word written with shifts, masks and adds only, so that GCC
// vectorises it with SSE2 (a popcount instruction needs -mpopcnt, which we do not assume).
template <class Word>
inline Word bit_count(Word x) {
  constexpr Word m1 = static_cast<Word>(0x5555555555555555ull);
  constexpr Word m2 = static_cast<Word>(0x3333333333333333ull);
  constexpr Word m4 = static_cast<Word>(0x0f0f0f0f0f0f0f0full);
  x = x - ((x >> 1) & m1);
  x = (x & m2) + ((x >> 2) & m2);
  x = (x + (x >> 4)) & m4;
  x += x >> 8;
  x += x >> 16;
  if constexpr (sizeof(Word) == 8) x += x >> 32;
  return x & 0x7f;
}

// The right row reversed, so that the candidates of a left pixel (right x = u − lo − k for
// k = 0, 1, …) are read in ascending memory order.
template <class Word>
struct ReversedRow {
  std::vector<Word> code;
  std::vector<std::uint8_t> valid;
};

template <class Word>
void reverse_row(const CensusImage& right, int y, ReversedRow<Word>& row) {
  const int w = right.codes.width();
  for (int x = 0; x < w; ++x) {
    row.code[w - 1 - x] = static_cast<Word>(right.codes(x, y));
    row.valid[w - 1 - x] = right.valid(x, y);
  }
}

#ifdef DIASTEREO_SIMD_DISPATCH
#define DIASTEREO_VPOPCNT_TARGET target("avx512f,avx512bw,avx512vl,avx512vpopcntdq")

// 64 / sizeof(Word) candidates from k on, with AVX-512's vector bit count; `lanes` masks the
// loads and the store at the end of the row.
template <class Word>
__attribute__((DIASTEREO_VPOPCNT_TARGET)) inline void vpopcnt_block(__m512i left, __m128i invalid,
                                                                    const Word* code,
                                                                    const std::uint8_t* valid,
                                                                    std::uint8_t* cost, int k,
                                                                    __mmask16 lanes) {
  const __m128i ok = _mm_maskz_loadu_epi8(lanes, valid + k);
  const __mmask16 usable = _mm_test_epi8_mask(ok, ok);
  // The narrowing conversion keeps `invalid` where the right pixel has no data.
  __m128i distance;
  if constexpr (sizeof(Word) == 4) {
    const __m512i x = _mm512_xor_si512(_mm512_maskz_loadu_epi32(lanes, code + k), left);
    distance = _mm512_mask_cvtepi32_epi8(invalid, usable, _mm512_popcnt_epi32(x));
  } else {
    const auto eight = static_cast<__mmask8>(lanes);
    const __m512i x = _mm512_xor_si512(_mm512_maskz_loadu_epi64(eight, code + k), left);
    distance =
        _mm512_mask_cvtepi64_epi8(invalid, static_cast<__mmask8>(usable), _mm512_popcnt_epi64(x));
  }
  _mm_mask_storeu_epi8(cost + k, lanes, distance);
}

// The costs of one pixel with the vector bit count (VPOPCNTD/Q, Ice Lake and Zen 4 onwards):
// one instruction for bit_count's dozen. A function of its own: GCC does not inline it into a
// caller without that target, so it is called once per pixel.
template <class Word>
__attribute__((DIASTEREO_VPOPCNT_TARGET, noinline)) void costs_with_vpopcnt(
    Word left_code, const Word* code, const std::uint8_t* valid, int count, std::uint8_t max_cost,
    std::uint8_t* cost) {
  constexpr int kLanes = 64 / sizeof(Word);
  const __m512i left = sizeof(Word) == 4 ? _mm512_set1_epi32(static_cast<int>(left_code))
                                         : _mm512_set1_epi64(static_cast<long long>(left_code));
  const __m128i invalid = _mm_set1_epi8(static_cast<char>(max_cost));
  constexpr auto all = static_cast<__mmask16>((1u << kLanes) - 1);
  int k = 0;
  for (; k + kLanes <= count; k += kLanes)
    vpopcnt_block<Word>(left, invalid, code, valid, cost, k, all);
  if (k < count)
    vpopcnt_block<Word>(left, invalid, code, valid, cost, k,
                        static_cast<__mmask16>((1u << (count - k)) - 1));
}

bool has_vector_bit_count() {
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512vpopcntdq") && __builtin_cpu_supports("avx512vl");
  }();
  return has && simd_level() == SimdLevel::Avx512;
}
#endif

template <class Word>
void costs_of_pixel(Word left_code, const ReversedRow<Word>& row, int first, int count,
                    std::uint8_t max_cost, std::uint8_t* cost, bool vector_bit_count) {
  const Word* code = row.code.data() + first;
  const std::uint8_t* valid = row.valid.data() + first;
#ifdef DIASTEREO_SIMD_DISPATCH
  if (vector_bit_count)
    return costs_with_vpopcnt<Word>(left_code, code, valid, count, max_cost, cost);
#else
  (void)vector_bit_count;
#endif
  for (int k = 0; k < count; ++k) {
    const auto distance = static_cast<std::uint8_t>(bit_count<Word>(left_code ^ code[k]));
    cost[k] = valid[k] ? distance : max_cost;
  }
}

template <class Word>
void cost_row(const CensusImage& left, const CensusImage& right, const DisparityWindows& windows,
              std::uint8_t max_cost, int y, ReversedRow<Word>& row, std::uint8_t* out,
              bool vector_bit_count) {
  const int w = windows.width, span = windows.span;
  reverse_row(right, y, row);
  for (int x = 0; x < w; ++x, out += span) {
    const std::size_t i = windows.index(x, y);
    const int lo = windows.lo[i], last = windows.hi[i] - lo;
    if (!left.valid(x, y)) {
      std::fill(out, out + span, max_cost);
      out[0] = out[1] = 0;
      continue;
    }
    // Slot k looks at right x = u − lo − k: inside the image for k in [first_k, last_k].
    const int first_k = std::clamp(x - lo - w + 1, 0, span);
    const int last_k = std::min(last, x - lo);
    if (last_k < first_k) {
      std::fill(out, out + span, max_cost);
      continue;
    }
    std::fill(out, out + first_k, max_cost);
    std::fill(out + last_k + 1, out + span, max_cost);
    const int first_reversed = w - 1 - (x - lo - first_k);
    costs_of_pixel<Word>(static_cast<Word>(left.codes(x, y)), row, first_reversed,
                         last_k - first_k + 1, max_cost, out + first_k, vector_bit_count);
  }
}

template <class Word>
void fill_costs(const CensusImage& left, const CensusImage& right, const DisparityWindows& windows,
                CostVolume& volume, int threads) {
  const int w = windows.width, h = windows.height;
  const auto max_cost = static_cast<std::uint8_t>(volume.max_cost);
#ifdef DIASTEREO_SIMD_DISPATCH
  const bool vector_bit_count = has_vector_bit_count();
#else
  const bool vector_bit_count = false;
#endif
#pragma omp parallel num_threads(threads)
  {
    ReversedRow<Word> row{std::vector<Word>(w), std::vector<std::uint8_t>(w)};
#pragma omp for schedule(static)
    for (int y = 0; y < h; ++y)
      with_simd([&] {
        cost_row<Word>(left, right, windows, max_cost, y, row,
                       volume.cost.data() + static_cast<std::size_t>(y) * w * windows.span,
                       vector_bit_count);
      });
  }
}

}  // namespace

CostVolume census_cost_volume(const CensusImage& left, const CensusImage& right, int census_bits,
                              const DisparityWindows& windows, const Execution& execution) {
  const int w = windows.width, h = windows.height;
  if (left.codes.width() != w || left.codes.height() != h || right.codes.width() != w ||
      right.codes.height() != h)
    throw_input_error("rectified images and disparity windows differ in size: left ",
                      left.codes.width(), "x", left.codes.height(), ", right ", right.codes.width(),
                      "x", right.codes.height(), ", windows ", w, "x", h);
  CostVolume volume;
  volume.width = w, volume.height = h, volume.span = windows.span;
  volume.max_cost = census_bits;
  volume.cost = VolumeBuffer<std::uint8_t>(static_cast<std::size_t>(w) * h * windows.span);
  const int threads = execution.resolved_threads();
  // 32-bit words when the codes fit: twice the SIMD lanes for the bit count.
  if (census_bits <= 32)
    fill_costs<std::uint32_t>(left, right, windows, volume, threads);
  else
    fill_costs<std::uint64_t>(left, right, windows, volume, threads);
  return volume;
}

}  // namespace diastereo::stereo
