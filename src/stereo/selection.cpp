#include "diastereo/stereo/selection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "diastereo/core/error.hpp"
#include "diastereo/core/simd.hpp"
#include "sgm_kernels.hpp"

namespace diastereo::stereo {

const NameTable<Subpixel>& subpixel_names() {
  static const NameTable<Subpixel> names(
      "sub-pixel method",
      {{Subpixel::None, "none"}, {Subpixel::VFit, "vfit"}, {Subpixel::Parabola, "parabola"}});
  return names;
}

double subpixel_offset(Subpixel mode, double before, double centre, double after) {
  if (mode == Subpixel::None) return 0.0;
  if (mode == Subpixel::VFit) {
    // The steeper side fixes the slope of both arms; the arms meet at the minimum.
    const double slope = std::max(after - centre, before - centre);
    return slope > 0 ? (before - after) / (2 * slope) : 0.0;
  }
  const double curvature = before - 2 * centre + after;
  if (curvature <= 0) return 0.0;
  return std::clamp((before - after) / (2 * curvature), -0.5, 0.5);
}

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr std::uint8_t kNoConfidence = 255;
constexpr std::int16_t kNone = std::numeric_limits<std::int16_t>::max();

// One row of the scores the selection compares, S or S − (passes − 1)·C, as 16-bit values
// (0 ≤ (passes − 1)·C ≤ S < 2^15, so both fit), computed once and shared by both views: S is
// the row itself (the default: no copy), S − (passes − 1)·C goes to `scratch`. Slots past a
// pixel's window get kNone, so that no winner can come from them.
const std::int16_t* row_scores(const AggregatedRow& row, const CostVolume& c,
                               const DisparityWindows& win, int weight, std::int16_t* scratch) {
  const AggregatedVolume& v = *row.volume;
  const int y = row.y;
  const std::size_t n = static_cast<std::size_t>(v.width) * v.span;
  const std::int16_t* sum = row.sums;
  const std::uint8_t* cost = c.at(0, y);
  const auto w = static_cast<std::int16_t>(weight);
  std::int16_t* out = w == 0 ? row.sums : scratch;
  if (w != 0)
    for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<std::int16_t>(sum[i] - w * cost[i]);
  for (int x = 0; x < v.width; ++x) {
    const std::size_t i = win.index(x, y);
    std::int16_t* s = out + static_cast<std::size_t>(x) * v.span;
    std::fill(s + (win.hi[i] - win.lo[i] + 1), s + v.span, kNone);
  }
  return out;
}

std::int16_t lowest(const std::int16_t* v, int begin, int end) {
  std::int16_t m = kNone;
  for (int k = begin; k < end; ++k) m = std::min(m, v[k]);
  return m;
}

// The first slot holding `value`; 16-bit indices so that the loop vectorises.
int first_of(const std::int16_t* v, int count, std::int16_t value) {
  const auto none = static_cast<std::int16_t>(count);
  std::int16_t first = none;
  for (int k = 0; k < count; ++k)
    first = std::min(first, v[k] == value ? static_cast<std::int16_t>(k) : none);
  return first;
}

struct Winner {
  int slot = 0;
  std::int16_t best = kNone;
  std::int16_t runner_up = kNone;  // best at least two slots away
};

Winner left_winner(const std::int16_t* scores, int slots, bool runner_up, bool wide) {
  Winner w;
#ifdef DIASTEREO_WIDE_KERNELS
  if (wide) {
    const kernels::ScoreWinner found = kernels::winner_avx512(scores, slots, kNone);
    w.best = found.best, w.slot = found.slot;
    if (runner_up) w.runner_up = found.runner_up;
    return w;
  }
#else
  (void)wide;
#endif
  w.best = lowest(scores, 0, slots);
  w.slot = first_of(scores, slots, w.best);
  if (runner_up)
    w.runner_up = std::min(lowest(scores, 0, std::max(0, w.slot - 1)),
                           lowest(scores, std::min(slots, w.slot + 2), slots));
  return w;
}

bool unique_enough(const Winner& w, double uniqueness) {
  if (uniqueness >= 1.0 || w.runner_up == kNone) return true;
  return w.best < uniqueness * w.runner_up;
}

int agreeing_passes(const AggregatedVolume& v, int x, int y, int slot) {
  int count = 0;
  for (int r = 0; r < v.passes; ++r) count += v.best_of_pass(r, x, y) == slot;
  return count;
}

// 1 / n for the n ≤ 9 pixels of a 3×3 block: a multiplication instead of a division per sample.
constexpr double kInverse[10] = {0,       1,       1.0 / 2, 1.0 / 3, 1.0 / 4,
                                 1.0 / 5, 1.0 / 6, 1.0 / 7, 1.0 / 8, 1.0 / 9};

// The mean census cost of disparity d over the 3×3 pixels around (x, y) that have d in their
// window and data; false when the centre has none.
bool local_cost(const CostVolume& c, const DisparityWindows& win, const ImageU8& left_valid, int x,
                int y, int d, double& value) {
  int sum = 0, used = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= win.width || yy >= win.height || !left_valid(xx, yy)) continue;
      const std::size_t i = win.index(xx, yy);
      if (d < win.lo[i] || d > win.hi[i]) continue;
      sum += c.at(xx, yy)[d - win.lo[i]];
      ++used;
    }
  if (used == 0) return false;
  value = sum * kInverse[used];
  return true;
}

// The common case of the five local costs at once: same windows everywhere, (x, y) inside,
// d − 2 … d + 2 in the window. False when it does not apply.
bool local_costs_fast(const CostVolume& c, const DisparityWindows& win, const ImageU8& left_valid,
                      int x, int y, int d, double* cost, bool* have) {
  if (!win.uniform || x < 1 || y < 1 || x + 1 >= win.width || y + 1 >= win.height ||
      d - 2 < win.d_min || d + 2 > win.d_max)
    return false;
  const int first_slot = d - 2 - win.d_min;
  int sum[5] = {0, 0, 0, 0, 0}, used = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    const std::uint8_t* valid = &left_valid(x - 1, y + dy);
    const std::uint8_t* row = c.at(x - 1, y + dy) + first_slot;
    for (int dx = 0; dx < 3; ++dx, row += c.span) {
      const int take = valid[dx] ? 1 : 0;
      used += take;
      for (int i = 0; i < 5; ++i) sum[i] += take * row[i];
    }
  }
  for (int i = 0; i < 5; ++i) cost[i] = sum[i] * kInverse[used], have[i] = used > 0;
  return true;
}

// Sub-pixel position of the minimum of the local census costs next to S's choice d: the fit is
// centred on the lowest of d − 1, d, d + 1 (S, smoothed by the penalties, may sit one off the
// local minimum on slanted surfaces) and the result is kept within half a pixel of d, so that
// the refinement never overrules the aggregation; d itself when samples are missing.
double refine_on_costs(const CostVolume& c, const DisparityWindows& win, const ImageU8& left_valid,
                       Subpixel mode, int x, int y, int d) {
  double cost[5];  // disparities d − 2 … d + 2
  bool have[5];
  if (!local_costs_fast(c, win, left_valid, x, y, d, cost, have))
    for (int i = 0; i < 5; ++i) have[i] = local_cost(c, win, left_valid, x, y, d - 2 + i, cost[i]);
  if (!have[2]) return d;
  int centre = 2;
  if (have[1] && cost[1] < cost[centre]) centre = 1;
  if (have[3] && cost[3] < cost[centre]) centre = 3;
  if (!have[centre - 1] || !have[centre + 1]) return d;
  const double minimum =
      d - 2 + centre + subpixel_offset(mode, cost[centre - 1], cost[centre], cost[centre + 1]);
  return std::clamp(minimum, d - 0.5, d + 0.5);
}

void select_left_row(const AggregatedVolume& v, const CostVolume& c, const std::int16_t* scores,
                     const DisparityWindows& win, const ImageU8& left_valid,
                     const SelectionOptions& o, int y, Selection& out, std::size_t& not_unique) {
  const bool two_maps = !out.left_for_check.empty();
  const bool confidence = !out.confidence.empty();
  const bool wide = simd_level() == SimdLevel::Avx512;
  for (int x = 0; x < win.width; ++x, scores += win.span) {
    out.left(x, y) = kNaN;
    if (two_maps) out.left_for_check(x, y) = kNaN;
    if (confidence) out.confidence(x, y) = kNoConfidence;
    if (!left_valid(x, y)) continue;
    const std::size_t i = win.index(x, y);
    const int slots = win.hi[i] - win.lo[i] + 1;
    const Winner w = left_winner(scores, slots, o.uniqueness < 1.0, wide);
    if (confidence)
      out.confidence(x, y) = static_cast<std::uint8_t>(agreeing_passes(v, x, y, w.slot));
    if (!unique_enough(w, o.uniqueness)) {
      ++not_unique;
      continue;
    }
    const int d = win.lo[i] + w.slot;
    double on_sums = d;
    if (w.slot > 0 && w.slot < slots - 1)
      on_sums += subpixel_offset(o.subpixel, scores[w.slot - 1], w.best, scores[w.slot + 1]);
    if (o.subpixel != Subpixel::None && o.subpixel_on_costs) {
      out.left(x, y) = static_cast<float>(refine_on_costs(c, win, left_valid, o.subpixel, x, y, d));
      out.left_for_check(x, y) = static_cast<float>(on_sums);
    } else {
      out.left(x, y) = static_cast<float>(on_sums);
    }
  }
}

// The right view's score of disparity d at right pixel xr is the score of left pixel xr + d
// at d, when d lies in that pixel's window.
bool right_score(const std::int16_t* scores, const DisparityWindows& win, const ImageU8& left_valid,
                 int xr, int y, int d, int& value) {
  const int xl = xr + d;
  if (xl < 0 || xl >= win.width || !left_valid(xl, y)) return false;
  const std::size_t i = win.index(xl, y);
  if (d < win.lo[i] || d > win.hi[i]) return false;
  value = scores[static_cast<std::size_t>(xl) * win.span + (d - win.lo[i])];
  return true;
}

// Every left candidate (xl, d) offers itself to right pixel xl − d. Left pixels in ascending
// order means ascending d for each right pixel, so ties go to the smallest d, as on the left.
// `best` and `from` have `pad` entries before right pixel 0 and after the last.
void select_right_row(const std::int16_t* scores, const DisparityWindows& win,
                      const ImageU8& left_valid, const ImageU8& right_valid,
                      const SelectionOptions& o, int y, int pad, std::vector<std::int16_t>& best,
                      std::vector<std::int16_t>& from, ImageF& right) {
  const int w = win.width;
  std::fill(best.begin(), best.end(), kNone);
  const bool wide = simd_level() == SimdLevel::Avx512;
  for (int xl = 0; xl < w; ++xl) {
    if (!left_valid(xl, y)) continue;
    const int base = xl - win.lo[win.index(xl, y)];
    const std::int16_t* s = scores + static_cast<std::size_t>(xl) * win.span;
    const auto who = static_cast<std::int16_t>(xl);
    int done = 0;
#ifdef DIASTEREO_WIDE_KERNELS
    if (wide)
      done = kernels::offer_to_right_avx512(s, win.span, base, who, best.data() + pad,
                                            from.data() + pad);
#else
    (void)wide;
#endif
    kernels::offer_to_right(s, win.span, base, who, best.data() + pad, from.data() + pad, done);
  }
  for (int xr = 0; xr < w; ++xr) {
    right(xr, y) = kNaN;
    const int lowest = best[pad + xr];
    if (!right_valid(xr, y) || lowest == kNone) continue;
    const int d = from[pad + xr] - xr;
    int before = 0, after = 0;
    double offset = 0;
    if (right_score(scores, win, left_valid, xr, y, d - 1, before) &&
        right_score(scores, win, left_valid, xr, y, d + 1, after))
      offset = subpixel_offset(o.subpixel, before, lowest, after);
    right(xr, y) = static_cast<float>(d + offset);
  }
}

}  // namespace

struct RowSelection::Scratch {
  std::vector<std::int16_t> scores;      // one row of S − (passes − 1)·C (overcount fix only)
  std::vector<std::int16_t> best, from;  // the right view's winners, padded
  std::size_t not_unique = 0;
};

RowSelection::RowSelection(const CostVolume& costs, const DisparityWindows& windows,
                           const ImageU8& left_valid, const ImageU8& right_valid,
                           const SelectionOptions& options, int threads)
    : costs_(costs),
      windows_(windows),
      left_valid_(left_valid),
      right_valid_(right_valid),
      options_(options),
      scratch_(std::max(1, threads)) {
  const int w = windows.width, h = windows.height;
  if (w > std::numeric_limits<std::int16_t>::max())
    throw_input_error("rectified pair is ", w,
                      " px wide; the matcher takes up to 32767: ", "match it in tiles");
  out_ = Selection{ImageF(w, h), ImageF(w, h), ImageF(), ImageU8(), 0};
  if (options.confidence) out_.confidence = ImageU8(w, h);
  if (options.subpixel != Subpixel::None && options.subpixel_on_costs)
    out_.left_for_check = ImageF(w, h);
}

RowSelection::~RowSelection() = default;

void RowSelection::select_row(const AggregatedRow& row) {
  Scratch& s = scratch_.at(static_cast<std::size_t>(row.thread));
  const int w = windows_.width;
  // Offers reach right pixels xl − lo − k: up to d_max + span before the image and −d_min
  // after it; the wide kernel's aligned blocks up to 31 more either side.
  const int pad = windows_.span + std::max(std::abs(windows_.d_min), std::abs(windows_.d_max)) + 40;
  const int weight = options_.overcount_fix ? row.volume->passes - 1 : 0;
  if (s.best.empty()) s.best.resize(w + 2 * pad), s.from.resize(w + 2 * pad);
  if (weight != 0 && s.scores.empty()) s.scores.resize(static_cast<std::size_t>(w) * windows_.span);
  with_simd([&] {
    const std::int16_t* scores = row_scores(row, costs_, windows_, weight, s.scores.data());
    select_left_row(*row.volume, costs_, scores, windows_, left_valid_, options_, row.y, out_,
                    s.not_unique);
    select_right_row(scores, windows_, left_valid_, right_valid_, options_, row.y, pad, s.best,
                     s.from, out_.right);
  });
}

Selection RowSelection::take() {
  out_.not_unique = 0;
  for (const Scratch& s : scratch_) out_.not_unique += s.not_unique;
  return std::move(out_);
}

}  // namespace diastereo::stereo
