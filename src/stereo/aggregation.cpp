#include "diastereo/stereo/aggregation.hpp"

#include <omp.h>

#include <algorithm>

#include "diastereo/core/error.hpp"
#include "group_runner.hpp"
#include "sweep_plan.hpp"

// The aggregation's two parts: its plan and memory (sweep_plan.hpp / .cpp) and the engine that
// runs a group of passes (group_runner.hpp); here the entry points that tie them.

namespace diastereo::stereo {
namespace {

using namespace sweep;

// Hands the rows of a complete volume to the consumer.
void hand_over_rows(AggregatedVolume& volume, const RowConsumer& consume, int threads) {
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int y = 0; y < volume.height; ++y)
    consume({y, volume.sum.data() + static_cast<std::size_t>(y) * volume.width * volume.span,
             &volume, omp_get_thread_num()});
}

// Both entry points: with a consumer, the rows go to it (from the last row group when every
// group scans rows, else from the complete volume).
AggregatedVolume aggregate(const CostVolume& costs, const DisparityWindows& windows,
                           const AggregationOptions& options, const Execution& execution,
                           const RowConsumer* consume) {
  check_aggregation_options(options, costs.max_cost);
  if (windows.width != costs.width || windows.height != costs.height || windows.span != costs.span)
    throw_runtime_error("internal: cost volume and disparity windows differ in shape");
  AggregatedVolume out;
  out.width = costs.width, out.height = costs.height, out.span = costs.span;
  out.passes = aggregation_passes(options);
  const int threads = execution.resolved_threads();
  const std::vector<SweepPlan> groups = split_into_groups(plan_for(options), threads);
  const bool rows_only = !has_column_groups(groups);
  const bool hand_over = consume && rows_only;
  const bool narrow_l = plan_is_narrow(options, costs.max_cost);
  const bool byte_totals = byte_line_totals(groups, options, costs.max_cost);
  const int wait_bytes = waiting_bytes(groups, options, costs.max_cost, consume != nullptr);
  const bool narrow = wait_bytes == 1;
  // Not cleared: the first sweep writes every sum, each pass every argmin.
  VolumeBuffer<std::uint8_t> narrow_sums(narrow ? costs.cost.size() : 0);
  if (wait_bytes == 2) out.sum = VolumeBuffer<std::int16_t>(costs.cost.size());
  if (options.pass_argmins)
    out.pass_best = VolumeBuffer<std::uint16_t>(static_cast<std::size_t>(out.passes) * costs.width *
                                                costs.height);

  std::size_t total_lines = 0;
  for (const SweepPlan& g : groups) total_lines += g.order.row_major ? costs.height : costs.width;
  ProgressCounter progress(execution.progress_sink(), total_lines, "aggregating");
  // Row groups first, then column groups: a phase's groups share one kind of line lock. Every
  // plan has row groups, whose first writer of each row initialises S.
  bool initialised = false;
  for (const bool rows : {true, false}) {
    std::vector<const SweepPlan*> phase;
    for (const SweepPlan& g : groups)
      if (g.order.row_major == rows) phase.push_back(&g);
    if (phase.empty()) continue;
    if (!rows && !initialised) std::fill(out.sum.data(), out.sum.data() + out.sum.size(), 0);
    LineLocks locks(rows ? costs.height : costs.width, static_cast<int>(phase.size()), initialised,
                    hand_over ? consume : nullptr, narrow ? narrow_sums.data() : nullptr);
    const int team = std::min(threads, static_cast<int>(phase.size()));
#pragma omp parallel for schedule(dynamic, 1) num_threads(team)
    for (std::size_t g = 0; g < phase.size(); ++g) {
      if (narrow_l && byte_totals) {
        GroupRunner<std::uint8_t, std::uint8_t> runner(*phase[g], costs, windows, options, out,
                                                       locks, progress);
        with_simd([&] { runner.run(); });
      } else if (narrow_l) {
        GroupRunner<std::uint8_t, std::int16_t> runner(*phase[g], costs, windows, options, out,
                                                       locks, progress);
        with_simd([&] { runner.run(); });
      } else {
        GroupRunner<std::int16_t, std::int16_t> runner(*phase[g], costs, windows, options, out,
                                                       locks, progress);
        with_simd([&] { runner.run(); });
      }
    }
    initialised = true;
  }
  if (consume && !rows_only) hand_over_rows(out, *consume, threads);
  return out;
}

}  // namespace

AggregatedVolume aggregate_costs(const CostVolume& costs, const DisparityWindows& windows,
                                 const AggregationOptions& options, const Execution& execution) {
  return aggregate(costs, windows, options, execution, nullptr);
}

void aggregate_costs_by_row(const CostVolume& costs, const DisparityWindows& windows,
                            const AggregationOptions& options, const RowConsumer& consume,
                            const Execution& execution) {
  aggregate(costs, windows, options, execution, &consume);
}

}  // namespace diastereo::stereo
