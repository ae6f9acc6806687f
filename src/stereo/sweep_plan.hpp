#pragma once
// The plan of an aggregation (private to src/stereo): which passes there are, how they are
// grouped into sweeps that threads run side by side, and what their sums take in memory (bytes
// or 16 bits, the rows that wait for their last group). aggregation.cpp runs the plan
// (group_runner.hpp); sgm.cpp sizes its memory from the same functions, so that the estimate
// and the run cannot disagree.

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "diastereo/core/simd.hpp"
#include "diastereo/stereo/aggregation.hpp"
#include "sgm_kernels.hpp"

namespace diastereo::stereo::sweep {

// L of a slot outside a neighbour's window, by the type L is stored in: larger than any
// reachable L (see plan_is_narrow for bytes).
template <class L>
constexpr L kUnreachable = std::is_same_v<L, std::uint8_t> ? L(255) : L(kernels::kUnreachable);
constexpr int kMaxFusedPasses = 6;  // a sweep holds at most six SGM passes (16 paths)
constexpr int kGuard = 8;  // sentinel slots on each side of a re-aligned L vector (d − 1, d + 1)
constexpr int kLineBytes = 64;  // a cache line: where each buffered L vector's slot 0 starts
constexpr int kRing = 2;        // buffered lines per pass: the current one and the one before

// The register width of the byte kernel at an instruction-set level (0: the SSE2 kernel only).
inline int wide_register_bytes(SimdLevel level) {
  switch (level) {
    case SimdLevel::Avx512: return 64;
    case SimdLevel::Avx2: return 32;
    case SimdLevel::Baseline: break;
  }
  return 0;
}

// Slot 0 of every buffered L vector starts a cache line, with a line of guards before it (the
// end of the previous vector's stride) and at least a line after its last slot: the kernels'
// loads of Lq(d) and stores of L are then aligned, where vectors starting 8 bytes into a line
// split every one of them across two (aggregation −7 % on two threads, −10 % on one).
constexpr int lead_guards(std::size_t element_bytes) {
  return kLineBytes / static_cast<int>(element_bytes);
}
inline int buffered_stride(int span, std::size_t element_bytes) {
  const int lead = lead_guards(element_bytes);
  return lead + (span + lead - 1) / lead * lead;
}

struct Offset {
  int dx, dy;  // image offset from p to the neighbour q whose L_r(q) feeds L_r(p)
};

struct ScanOrder {
  bool row_major;  // lines are rows (else columns)
  int sx, sy;      // +1: ascending x (y), −1: descending
};

// A neighbour in the frame of the scan: `along` the line, `across` lines (−1: the previous
// line, 0: the current one). Valid neighbours are (−1, 0), (a, −1) with |a| ≤ 2, and (+1, 0)
// for a pass that runs backwards along each line (OpenCV's fifth path).
struct Neighbour {
  int along, across;
};

struct PassPlan {
  std::vector<Neighbour> neighbours;
  bool backwards = false;  // scans each line from its end (only for a single (+1, 0) neighbour)
  int index = 0;           // where its per-pixel argmin goes in AggregatedVolume::pass_best

  // No neighbour on another line: the pass needs the previous pixel, not the previous line,
  // and keeps kRing vectors instead of kRing lines (the line buffers are the aggregation's
  // working set, 1.7 MB for SGM-8 at 634 px × 320 slots with lines for all: more than a 1 MB
  // L2).
  bool along_line_only() const {
    return std::all_of(neighbours.begin(), neighbours.end(),
                       [](const Neighbour& n) { return n.across == 0; });
  }

  // A single neighbour ahead on the previous line, (a, −1) with a ≥ 1: pixel x of a line
  // replaces x of the line before, which only pixel x − a read, so one line suffices (SGM's
  // (+1, −1) and knight passes; the working set then fits a 1 MB L2 better).
  bool one_line() const {
    return neighbours.size() == 1 && neighbours[0].across == -1 && neighbours[0].along >= 1;
  }

  // How many L vectors the pass keeps (vector_index).
  std::size_t buffered_vectors(int length) const {
    if (along_line_only()) return kRing;
    return static_cast<std::size_t>(one_line() ? 1 : kRing) * length;
  }
};

struct SweepPlan {
  ScanOrder order;
  std::vector<PassPlan> passes;
  bool needs_previous_line = false;
};

// The sweeps of the options: SGM's passes, or MGM's with their neighbours.
std::vector<SweepPlan> plan_for(const AggregationOptions& o);
// Splits the sweeps into about `threads` groups (never below one pass).
std::vector<SweepPlan> split_into_groups(const std::vector<SweepPlan>& sweeps, int threads);
bool has_column_groups(const std::vector<SweepPlan>& groups);
// Whether L is stored in bytes, exactly.
bool plan_is_narrow(const AggregationOptions& o, int max_cost);
// Whether every group's line totals fit a byte.
bool byte_line_totals(const std::vector<SweepPlan>& groups, const AggregationOptions& o,
                      int max_cost);
// Whether the lines waiting for their last row group fit a byte.
bool narrow_partial_sums(const std::vector<SweepPlan>& groups, const AggregationOptions& o,
                         int max_cost);
// Bytes per slot of the sums the rows keep while they wait for their last group (0, 1 or 2).
int waiting_bytes(const std::vector<SweepPlan>& groups, const AggregationOptions& o, int max_cost,
                  bool consumer);

}  // namespace diastereo::stereo::sweep
