#include "sweep_plan.hpp"

#include <algorithm>
#include <limits>
#include <mutex>

#include "diastereo/core/error.hpp"

namespace diastereo::stereo {
namespace sweep {
namespace {

Neighbour to_scan_frame(Offset o, ScanOrder s) {
  return s.row_major ? Neighbour{o.dx * s.sx, o.dy * s.sy} : Neighbour{o.dy * s.sy, o.dx * s.sx};
}

PassPlan make_pass(const std::vector<Offset>& offsets, ScanOrder order, int index) {
  PassPlan pass;
  pass.index = index;
  for (const Offset& o : offsets) pass.neighbours.push_back(to_scan_frame(o, order));
  for (const Neighbour& n : pass.neighbours) {
    const bool previous_line = n.across == -1 && std::abs(n.along) <= 2;
    const bool behind_in_line = n.across == 0 && n.along == -1;
    const bool ahead_in_line = n.across == 0 && n.along == 1 && pass.neighbours.size() == 1;
    if (!previous_line && !behind_in_line && !ahead_in_line)
      throw_runtime_error("internal: aggregation pass has a neighbour the scan has not reached");
    pass.backwards = ahead_in_line;
  }
  return pass;
}

void add_sweep(std::vector<SweepPlan>& sweeps, ScanOrder order,
               const std::vector<std::vector<Offset>>& passes, int& next_index) {
  SweepPlan sweep{order, {}, false};
  for (const auto& offsets : passes) {
    sweep.passes.push_back(make_pass(offsets, order, next_index++));
    for (const Neighbour& n : sweep.passes.back().neighbours)
      sweep.needs_previous_line |= n.across == -1;
  }
  sweeps.push_back(std::move(sweep));
}

// SGM: one neighbour per pass, p − r. Directions are grouped by the raster scan that reaches
// them, so a sweep streams the volume once for several passes.
std::vector<SweepPlan> sgm_plan(int paths) {
  const ScanOrder forward{true, 1, 1}, backward{true, -1, -1};
  std::vector<std::vector<Offset>> down, up;
  if (paths == 4) {
    down = {{{-1, 0}}, {{0, -1}}};
    up = {{{1, 0}}, {{0, 1}}};
  } else {
    down = {{{-1, 0}}, {{-1, -1}}, {{0, -1}}, {{1, -1}}};
    up = {{{1, 0}}, {{1, 1}}, {{0, 1}}, {{-1, 1}}};
  }
  if (paths == 16) {  // the eight knight moves: rows reach (±2, ∓1), columns (±1, ±2)
    down.push_back({{-2, -1}}), down.push_back({{2, -1}});
    up.push_back({{2, 1}}), up.push_back({{-2, 1}});
  }
  std::vector<SweepPlan> sweeps;
  int index = 0;
  if (paths == 5) {  // the four downward passes and right-to-left: one raster sweep
    down.push_back({{1, 0}});
    add_sweep(sweeps, forward, down, index);
    return sweeps;
  }
  add_sweep(sweeps, forward, down, index);
  add_sweep(sweeps, backward, up, index);
  if (paths == 16) {
    add_sweep(sweeps, ScanOrder{false, 1, 1}, {{{-1, -2}}, {{-1, 2}}}, index);
    add_sweep(sweeps, ScanOrder{false, -1, 1}, {{{1, -2}}, {{1, 2}}}, index);
  }
  return sweeps;
}

// MGM: s2p's eight passes (mgm_core.cc, struct Pass_setup), each with its own scan order and
// its four neighbours in s2p's order; the first T are used.
std::vector<SweepPlan> mgm_plan(int paths, int neighbours) {
  struct S2pPass {
    Offset n[4];
    int inc_x, inc_y, row_major;
  };
  static const S2pPass table[8] = {
      {{{-1, 0}, {0, -1}, {-1, -1}, {1, -1}}, 1, 1, 1},
      {{{1, 0}, {0, 1}, {1, 1}, {-1, 1}}, 0, 0, 1},
      {{{0, 1}, {-1, 0}, {-1, 1}, {-1, -1}}, 1, 0, 0},
      {{{0, -1}, {1, 0}, {1, -1}, {1, 1}}, 0, 1, 0},
      {{{-1, -1}, {1, -1}, {0, -1}, {1, 0}}, 0, 1, 1},
      {{{1, -1}, {1, 1}, {1, 0}, {0, 1}}, 0, 0, 0},
      {{{1, 1}, {-1, 1}, {0, 1}, {-1, 0}}, 1, 0, 1},
      {{{-1, 1}, {-1, -1}, {-1, 0}, {0, -1}}, 1, 1, 0},
  };
  std::vector<SweepPlan> sweeps;
  int index = 0;
  for (int p = 0; p < paths; ++p) {
    const S2pPass& s = table[p];
    const ScanOrder order{s.row_major == 1, s.inc_x ? 1 : -1, s.inc_y ? 1 : -1};
    add_sweep(sweeps, order, {std::vector<Offset>(s.n, s.n + neighbours)}, index);
  }
  return sweeps;
}

}  // namespace

std::vector<SweepPlan> plan_for(const AggregationOptions& o) {
  return o.mgm_neighbours == 1 ? sgm_plan(o.paths) : mgm_plan(o.paths, o.mgm_neighbours);
}

// Splits the sweeps into about `threads` groups (never splitting below one pass), so that the
// threads have independent work: e.g. 8 SGM paths on 2 threads run the downward and the upward
// sweep side by side, on 8 threads one pass each.
std::vector<SweepPlan> split_into_groups(const std::vector<SweepPlan>& sweeps, int threads) {
  const int per_sweep = std::max(
      1, (threads + static_cast<int>(sweeps.size()) - 1) / static_cast<int>(sweeps.size()));
  std::vector<SweepPlan> groups;
  for (const SweepPlan& sweep : sweeps) {
    const int n = static_cast<int>(sweep.passes.size());
    const int parts = std::min(n, per_sweep);
    for (int g = 0; g < parts; ++g) {
      SweepPlan group{sweep.order, {}, false};
      for (int p = g * n / parts; p < (g + 1) * n / parts; ++p) {
        group.passes.push_back(sweep.passes[p]);
        for (const Neighbour& nb : sweep.passes[p].neighbours)
          group.needs_previous_line |= nb.across == -1;
      }
      groups.push_back(std::move(group));
    }
  }
  return groups;
}

bool has_column_groups(const std::vector<SweepPlan>& groups) {
  return std::any_of(groups.begin(), groups.end(),
                     [](const SweepPlan& g) { return !g.order.row_major; });
}

// Whether L can be stored in bytes, exactly: every L ≤ max cost + P2 (the term added to C lies
// in [0, P2]), but the jump min L(q) + P2 must fit too, and min L(q) itself reaches max cost +
// P2 where per-pixel windows shift q's minimum out of p's window. So max cost + 2 P2 ≤ 254
// keeps every compared value below the guards' 255, and the sums are those of 16-bit L.
// MGM keeps 16 bits: its generic kernels (several neighbours, a rounded mean) vectorise worse
// on bytes widened to 16 bits than on 16 bits throughout (hard preset, one thread: 1.26 against
// 1.06 s), while SGM's fused kernel gains (0.18 against 0.26 s).
bool plan_is_narrow(const AggregationOptions& o, int max_cost) {
  return o.byte_storage && o.mgm_neighbours == 1 && max_cost + 2 * o.p2 <= 254;
}

// Whether every group's line totals fit a byte: each of its passes adds at most max cost + P2.
// The fused kernel then adds in bytes, without widening each L to 16 bits
// (docs/design/sgm-speed.md).
bool byte_line_totals(const std::vector<SweepPlan>& groups, const AggregationOptions& o,
                      int max_cost) {
  return std::all_of(groups.begin(), groups.end(), [&](const SweepPlan& g) {
    return g.passes.size() * static_cast<std::size_t>(max_cost + o.p2) <= 255;
  });
}

// Whether the lines waiting for their last row group fit a byte: they hold at most all passes
// but the smallest group's, each L ≤ max cost + P2 (halving the volume the rows wait in).
bool narrow_partial_sums(const std::vector<SweepPlan>& groups, const AggregationOptions& o,
                         int max_cost) {
  if (!o.byte_storage) return false;
  std::size_t passes = 0, smallest = std::numeric_limits<std::size_t>::max();
  for (const SweepPlan& g : groups)
    passes += g.passes.size(), smallest = std::min(smallest, g.passes.size());
  return (passes - smallest) * static_cast<std::size_t>(max_cost + o.p2) <= 255;
}

// Bytes per slot of the sums the rows keep while they wait for their last group: 0 when one
// group hands each row over as it finishes it, 1 when the partial sums fit a byte, else 2 (as
// without a consumer, or with column sweeps, where the whole volume is kept).
int waiting_bytes(const std::vector<SweepPlan>& groups, const AggregationOptions& o, int max_cost,
                  bool consumer) {
  if (!consumer || has_column_groups(groups)) return 2;
  if (groups.size() == 1) return 0;
  return narrow_partial_sums(groups, o, max_cost) ? 1 : 2;
}

}  // namespace sweep

using namespace sweep;

void check_aggregation_options(const AggregationOptions& o, int max_cost) {
  const bool mgm = o.mgm_neighbours > 1;
  if (o.mgm_neighbours < 1 || o.mgm_neighbours > 4)
    throw_usage_error("MGM neighbours must be 1 (plain SGM) to 4, got ", o.mgm_neighbours);
  if (mgm && o.paths != 4 && o.paths != 8)
    throw_usage_error("MGM runs 4 or 8 paths (s2p's passes), got ", o.paths,
                      "; use paths 4 or 8 with mgm");
  if (!mgm && o.paths != 4 && o.paths != 5 && o.paths != 8 && o.paths != 16)
    throw_usage_error("SGM runs 4, 5, 8 or 16 paths, got ", o.paths);
  if (o.p1 < 0 || o.p2 < o.p1)
    throw_usage_error("penalties need 0 <= P1 <= P2, got P1 = ", o.p1, ", P2 = ", o.p2);
  const int largest_p2 = 32767 / o.paths - max_cost;
  if (o.p2 > largest_p2)
    throw_usage_error("P2 = ", o.p2, " (in cost units) would overflow the 16-bit sums of ", o.paths,
                      " paths; the largest allowed is ", largest_p2);
}

int aggregation_passes(const AggregationOptions& options) {
  return options.paths;
}

std::size_t aggregation_scratch_bytes(int width, int height, int span,
                                      const AggregationOptions& options, int threads) {
  // The groups of a phase run at once: each pass holds kRing lines of L and minima (kRing
  // pixels for a pass along its line only), each group a line of totals and its scratch (at
  // most one group per pass) and, scanning rows, a row to hand over; each line a lock.
  std::size_t largest = 0;
  for (const bool rows : {true, false}) {
    std::size_t bytes = 0;
    for (const SweepPlan& group : split_into_groups(plan_for(options), threads)) {
      if (group.order.row_major != rows) continue;
      const std::size_t length = rows ? width : height, lines = rows ? height : width;
      for (const PassPlan& pass : group.passes)
        bytes +=
            pass.buffered_vectors(static_cast<int>(length)) * (buffered_stride(span, 2) + 1) * 2 +
            4 * kLineBytes;
      bytes += length * span * 2 + (kMaxFusedPasses + 1) * (span + 2 * kGuard) * 2;
      if (rows) bytes += length * span * 2;  // the row it hands to a consumer
      bytes += lines * (sizeof(std::mutex) + 1);
    }
    largest = std::max(largest, bytes);
  }
  return largest;
}

int waiting_sum_bytes(const AggregationOptions& options, int max_cost, int threads) {
  return waiting_bytes(split_into_groups(plan_for(options), threads), options, max_cost, true);
}

}  // namespace diastereo::stereo
