#include "diastereo/stereo/sgm.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

#include "diastereo/core/error.hpp"
#include "diastereo/core/progress.hpp"
#include "diastereo/stereo/filters.hpp"
#include "diastereo/stereo/options.hpp"

namespace diastereo::stereo {
namespace {

constexpr int kReferenceBits = 24;                 // P1 and P2 are given on the 5×5 census scale
constexpr std::uint64_t kImageBytesPerPixel = 72;  // see estimate_memory

class Stopwatch {
 public:
  double lap() {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    return s;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

std::size_t count_set(const ImageU8& mask) {
  std::size_t n = 0;
  for (std::uint8_t v : mask.values()) n += v != 0;
  return n;
}

std::size_t count_finite(const ImageF& image, int threads) {
  std::size_t n = 0;
  const float* v = image.data();
  const auto size = static_cast<std::ptrdiff_t>(image.size());
#pragma omp parallel for schedule(static) reduction(+ : n) num_threads(threads)
  for (std::ptrdiff_t i = 0; i < size; ++i) n += std::isfinite(v[i]);
  return n;
}

// The left-right check's verdict, applied to `left`: pixels the check rejected in `checked`.
void apply_rejections(const ImageF& checked, ImageF& left, int threads) {
  const auto size = static_cast<std::ptrdiff_t>(left.size());
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::ptrdiff_t i = 0; i < size; ++i)
    if (!std::isfinite(checked.data()[i]) && std::isfinite(left.data()[i]))
      left.data()[i] = std::numeric_limits<float>::quiet_NaN();
}

// No confidence where the post-processing left no disparity.
void clear_confidence(const ImageF& disparity, ImageU8& confidence, int threads) {
  const auto size = static_cast<std::ptrdiff_t>(disparity.size());
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::ptrdiff_t i = 0; i < size; ++i)
    if (!std::isfinite(disparity.data()[i])) confidence.data()[i] = 255;
}

// s2p's order (docs/design/s2p-behaviour.md §4.2 step 6): median on both maps, left-right check,
// speckles; then matches into no-data are dropped (§4.3). With the fit on the costs the check
// compares the S-refined left map with the (S-refined) right one, and its verdict goes to the
// output.
void post_process(Selection& maps, const ImageU8& right_valid, const SgmOptions& o, int threads,
                  SgmStats& stats) {
  const bool two_maps = !maps.left_for_check.empty();
  if (o.median) {
    const std::size_t before = count_finite(maps.left, threads);
    maps.left = median3x3(maps.left, threads);
    maps.right = median3x3(maps.right, threads);
    if (two_maps) maps.left_for_check = median3x3(maps.left_for_check, threads);
    stats.median_lost = before - count_finite(maps.left, threads);
  }
  if (o.left_right) {
    ImageF& checked = two_maps ? maps.left_for_check : maps.left;
    stats.left_right_rejected = left_right_check(checked, maps.right, o.left_right_tau, threads);
    if (two_maps) apply_rejections(checked, maps.left, threads);
  }
  stats.speckles_removed = remove_speckles(maps.left, o.speckle_size, o.speckle_range, threads);
  stats.unmatched_rejected = reject_unmatched(maps.left, right_valid, threads);
  stats.rims_removed = reject_foreground_rims(maps.left, o.rim_jump, o.rim_reach, threads);
  if (!maps.confidence.empty()) clear_confidence(maps.left, maps.confidence, threads);
}

}  // namespace

const NameTable<bool>& subpixel_source_names() {
  static const NameTable<bool> names("sub-pixel source", {{true, "costs"}, {false, "aggregate"}});
  return names;
}

void check_options(const SgmOptions& o) {
  sgm_options().validate(o);
}

bool uses_overcount_fix(const SgmOptions& o) {
  return o.overcount_fix.value_or(o.mgm);
}

AggregationOptions aggregation_options(const SgmOptions& o) {
  const double scale = static_cast<double>(census_bits(o.census)) / kReferenceBits;
  AggregationOptions a;
  a.paths = o.paths;
  a.mgm_neighbours = o.mgm ? o.mgm_neighbours : 1;
  a.p1 = static_cast<int>(std::lround(o.p1 * scale));
  a.p2 = static_cast<int>(std::lround(o.p2 * scale));
  a.pass_argmins = o.confidence;
  return a;
}

MemoryEstimate estimate_memory(int width, int height, int span, const SgmOptions& o, int threads) {
  const std::uint64_t pixels = static_cast<std::uint64_t>(width) * height;
  MemoryEstimate m;
  m.cost_volume = pixels * span;
  m.aggregate = static_cast<std::uint64_t>(
                    waiting_sum_bytes(aggregation_options(o), census_bits(o.census), threads)) *
                pixels * span;
  m.pass_minima = o.confidence ? 2 * pixels * o.paths : 0;
  // The aggregation's line buffers and the selection's per-thread rows of scores and right-view
  // winners: the selection runs inside the aggregation.
  const std::uint64_t selection_rows =
      static_cast<std::uint64_t>(threads) * (2ull * width * span + 4ull * (width + 4 * span));
  m.line_buffers = aggregation_scratch_bytes(width, height, span, aggregation_options(o), threads) +
                   selection_rows;
  // Two float inputs (8), two census images with masks (18), the windows (8), three maps (left,
  // left for the check, right: 12) and the confidence (1), the median's copies (12) and the
  // speckle filter's marks and stack (≤ 9): 68 bytes, rounded up.
  m.images = kImageBytesPerPixel * pixels;
  return m;
}

void check_memory(const MemoryEstimate& m, const SgmOptions& o, int width, int height, int span) {
  const std::uint64_t limit = static_cast<std::uint64_t>(o.memory_limit_mb) << 20;
  if (m.total() <= limit) return;
  const double pixels = static_cast<double>(width) * height;
  const double per_pixel = static_cast<double>(m.total()) / pixels;
  const double fitting_pixels = static_cast<double>(limit) / per_pixel;
  const double fixed = static_cast<double>(m.pass_minima + m.images) / pixels;
  // Per pixel and disparity: the costs' byte and the sums' 0, 1 or 2 (waiting_sum_bytes); the
  // line buffers grow with the span too, but are a few percent.
  const double per_slot = static_cast<double>(m.cost_volume + m.aggregate) / (pixels * span);
  const double fitting_span = (static_cast<double>(limit) / pixels - fixed) / per_slot;
  throw_resource_error(
      "matching ", width, "x", height, " pixels over ", span, " disparities needs ",
      (m.total() >> 20), " MiB (cost volume and sums: ", static_cast<int>(std::lround(per_slot)),
      " bytes per pixel and disparity), above "
      "memory_limit_mb ",
      o.memory_limit_mb, ": tile the pair smaller (about ",
      static_cast<long long>(std::sqrt(fitting_pixels)),
      " px square at this range), narrow the "
      "disparity range (",
      fitting_span >= 8 ? std::to_string(static_cast<long long>(fitting_span)) : std::string("no"),
      " disparities fit at this size), or raise memory_limit_mb");
}

SgmResult match_sgm(const ImageF& left, const ImageF& right, const DisparityWindows& windows,
                    const SgmOptions& options, const Execution& execution) {
  check_options(options);
  const int w = left.width(), h = left.height();
  if (right.width() != w || right.height() != h || windows.width != w || windows.height != h)
    throw_input_error("rectified images must have the same size: left ", w, "x", h, ", right ",
                      right.width(), "x", right.height(), ", disparity windows ", windows.width,
                      "x", windows.height);
  const int threads = execution.resolved_threads();
  check_memory(estimate_memory(w, h, windows.span, options, threads), options, w, h, windows.span);

  Progress& sink = execution.progress_sink();
  const auto stage = [&](double begin, double end) {
    return std::make_unique<ScaledProgress>(sink, begin, end);
  };
  SgmResult result;
  SgmStats& stats = result.stats;
  Stopwatch clock;

  const CensusImage cl = census_transform(left, options.census, {threads, nullptr});
  const CensusImage cr = census_transform(right, options.census, {threads, nullptr});
  stats.seconds["census"] = clock.lap();
  sink.update(0.05, "census");

  auto costs = std::make_unique<CostVolume>(
      census_cost_volume(cl, cr, census_bits(options.census), windows, {threads, nullptr}));
  stats.seconds["cost"] = clock.lap();
  sink.update(0.15, "costs");

  SelectionOptions select;
  select.subpixel = options.subpixel;
  select.subpixel_on_costs = options.subpixel_from_costs;
  select.uniqueness = options.uniqueness;
  select.overcount_fix = uses_overcount_fix(options);
  select.confidence = options.confidence;
  // The selection takes each row of S as the aggregation finishes it (aggregation.hpp), so
  // the "aggregation" time includes the selection of most rows.
  RowSelection selector(*costs, windows, cl.valid, cr.valid, select, threads);
  const auto aggregation_progress = stage(0.15, 0.95);
  aggregate_costs_by_row(*costs, windows, aggregation_options(options),
                         [&](const AggregatedRow& row) { selector.select_row(row); },
                         {threads, aggregation_progress.get()});
  stats.seconds["aggregation"] = clock.lap();
  Selection maps = selector.take();
  costs.reset();  // the volume goes before the post-processing allocates
  stats.seconds["selection"] = clock.lap();
  sink.update(0.95, "selection");

  stats.pixels = static_cast<std::size_t>(w) * h;
  stats.left_valid = count_set(cl.valid);
  stats.not_unique = maps.not_unique;
  post_process(maps, cr.valid, options, threads, stats);
  stats.valid = count_finite(maps.left, threads);
  stats.seconds["post_processing"] = clock.lap();
  sink.update(1.0, "done");

  result.disparity = std::move(maps.left);
  result.confidence = std::move(maps.confidence);
  return result;
}

}  // namespace diastereo::stereo
