#pragma once
// Semi-global aggregation of a cost volume (Hirschmüller 2008) and its MGM variant (Facciolo
// et al. 2015, as s2p runs it: docs/design/s2p-behaviour.md §4.2 step 3). Every pass r scans the
// image in one direction and computes
//   L_r(p, d) = C(p, d) + (1/T) Σ_{q ∈ N_r(p)} [min(L_r(q, d), L_r(q, d ± 1) + P1,
//                                                 min_d' L_r(q, d') + P2) − min_d' L_r(q, d')]
// with one neighbour q = p − r (T = 1, SGM) or the first T of the four already-scanned
// neighbours that s2p's MGM lists for the pass (T = 2 … 4). The passes are summed into S.
//
// Everything is 16-bit: L_r ≤ max cost + P2, so S ≤ passes · (max cost + P2), which
// check_aggregation_options keeps below 2^15 — the sums can neither wrap nor saturate.
// The passes are independent but for their sum, so threads take groups of passes (those
// sharing a scan order), each scanning the whole image with its own line buffers, and add each
// finished line into S under that line's lock. Being exact, the sums do not depend on the
// order of the additions: the result is bit-identical for any thread count.

#include <cstdint>
#include <functional>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/stereo/cost_volume.hpp"
#include "diastereo/stereo/volume_buffer.hpp"

namespace diastereo::stereo {

struct AggregationOptions {
  int paths = 8;           // SGM: 4, 5 (OpenCV's single-sweep set), 8 or 16; MGM: 4 or 8
  int mgm_neighbours = 1;  // 1: SGM; 2 … 4: MGM, s2p's TSGM (its 'mgm' recipe uses 3)
  int p1 = 8;              // penalties in cost units (already scaled to the census window)
  int p2 = 32;
  // Store L, and the rows waiting for their last pass group, in bytes wherever that is exact
  // (L: SGM with max cost + 2 P2 ≤ 254, the defaults by far; the rows: waiting_sum_bytes): twice
  // the lanes per register and half the memory traffic, the same sums bit for bit. false keeps 16
  // bits (the tests compare both).
  bool byte_storage = true;
  // Each pass's own argmin per pixel (AggregatedVolume::pass_best), from which the selection
  // counts the passes that agree with its choice (the confidence raster). It is a search over
  // the slots per pass and pixel, 15–18 % of the aggregation's time (docs/design/sgm-speed.md);
  // false leaves pass_best empty.
  bool pass_argmins = true;
};

// Error(Usage) for an unsupported path count or neighbour count, P1 < 0, P2 < P1, or a P2 so
// large that the 16-bit sums could overflow (the message gives the largest allowed P2).
void check_aggregation_options(const AggregationOptions& options, int max_cost);

// How many L_r passes the options run (= paths).
int aggregation_passes(const AggregationOptions& options);

// Bytes of the per-pass line buffers one aggregation holds at most (for the memory budget).
std::size_t aggregation_scratch_bytes(int width, int height, int span,
                                      const AggregationOptions& options, int threads);

struct AggregatedVolume {
  int width = 0, height = 0, span = 0, passes = 0;
  VolumeBuffer<std::int16_t> sum;         // S(p, k) = Σ_r L_r(p, k), (y·width + x)·span + k
  VolumeBuffer<std::uint16_t> pass_best;  // argmin_k L_r(p, k), (r·height + y)·width + x;
                                          // empty without AggregationOptions::pass_argmins

  const std::int16_t* at(int x, int y) const {
    return sum.data() + (static_cast<std::size_t>(y) * width + x) * span;
  }
  std::uint16_t best_of_pass(int pass, int x, int y) const {
    return pass_best[(static_cast<std::size_t>(pass) * height + y) * width + x];
  }
};

AggregatedVolume aggregate_costs(const CostVolume& costs, const DisparityWindows& windows,
                                 const AggregationOptions& options,
                                 const Execution& execution = {});

// One row of final sums, handed over while aggregate_costs_by_row runs.
struct AggregatedRow {
  int y = 0;
  // S(x, y, k) at sums[x · span + k]. The consumer may overwrite them (the selection marks the
  // slots past each pixel's window there instead of copying the row).
  std::int16_t* sums = nullptr;
  const AggregatedVolume* volume = nullptr;  // shape, passes, and pass_best (final for row y)
  int thread = 0;  // 0 … threads − 1: the worker calling, for per-thread scratch
};
using RowConsumer = std::function<void(const AggregatedRow&)>;

// Bytes per pixel and slot of the sums aggregate_costs_by_row keeps while rows wait for their
// last pass group: none when one group runs every pass (SGM 5 on one thread); 1 when
// they fit a byte (every pass scans rows, and all passes but one group's sum to at most 255 at
// this max cost and P2: SGM 4, 5 and 8 at the default penalties on 1 or 2 threads); else 2.
int waiting_sum_bytes(const AggregationOptions& options, int max_cost, int threads);

// The aggregation for a consumer that needs one row at a time (the selection): every row of S
// goes to `consume` exactly once, as soon as it is final, in no fixed order and from several
// threads at once (rows differ, so a consumer that writes only its row needs no lock). When
// every pass scans rows (SGM with 4, 5 or 8 paths), the last pass group to finish a row hands
// it over from its own cache: S is written once and read once instead of twice each, and
// the waiting rows take fewer bytes (docs/sgm-match.md, "Memory"). Other plans complete the
// volume first. The rows' values are those of aggregate_costs, bit for bit.
void aggregate_costs_by_row(const CostVolume& costs, const DisparityWindows& windows,
                            const AggregationOptions& options, const RowConsumer& consume,
                            const Execution& execution = {});

}  // namespace diastereo::stereo
