#include "diastereo/stereo/aggregation.hpp"

#include <omp.h>

#include <algorithm>
#include <limits>
#include <mutex>

#include "diastereo/core/error.hpp"
#include "diastereo/core/progress.hpp"
#include "diastereo/core/simd.hpp"
#include "sgm_kernels.hpp"

namespace diastereo::stereo {
namespace {

// L of a slot outside a neighbour's window, by the type L is stored in: larger than any
// reachable L (see plan_is_narrow for bytes).
template <class L>
constexpr L kUnreachable = std::is_same_v<L, std::uint8_t> ? L(255) : L(kernels::kUnreachable);
constexpr int kMaxFusedPasses = 6;  // a sweep holds at most six SGM passes (16 paths)
constexpr int kGuard = 8;  // sentinel slots on each side of a re-aligned L vector (d − 1, d + 1)
constexpr int kLineBytes = 64;  // a cache line: where each buffered L vector's slot 0 starts
constexpr int kRing = 2;        // buffered lines per pass: the current one and the one before

// The register width of the byte kernel at an instruction-set level (0: the SSE2 kernel only).
int wide_register_bytes(SimdLevel level) {
  switch (level) {
    case SimdLevel::Avx512: return 64;
    case SimdLevel::Avx2: return 32;
    case SimdLevel::Baseline: break;
  }
  return 0;
}

// The volumes are read once per sweep, pixel by pixel, from memory: the hardware prefetchers
// do not run far enough ahead of 300-byte vectors that are each done in ~150 ns (the load of the
// costs was a quarter of the aggregation's time). So the vectors a few pixels ahead are asked
// for in advance.
constexpr int kPrefetchAhead = 4;
// The commits add or copy a vector in a few ns: they ask further ahead.
constexpr int kCommitAhead = 16;
// … and when a line's totals go straight into the waiting sums (begin_line), their lines are
// fetched for writing this many pixels ahead: otherwise every store of a pixel's totals waits
// for its lines to come from memory (aggregation −11 % on two threads, −6 % on one; 6 to 16
// ahead measure alike).
constexpr int kDirectAhead = 8;

void prefetch(const void* p, std::size_t bytes, bool for_writing) {
  const char* c = static_cast<const char*>(p);
  for (std::size_t o = 0; o < bytes; o += 64) {
    if (for_writing)
      __builtin_prefetch(c + o, 1);
    else
      __builtin_prefetch(c + o, 0);
  }
}

// Slot 0 of every buffered L vector starts a cache line, with a line of guards before it (the
// end of the previous vector's stride) and at least a line after its last slot: the kernels'
// loads of Lq(d) and stores of L are then aligned, where vectors starting 8 bytes into a line
// split every one of them across two (aggregation −7 % on two threads, −10 % on one).
constexpr int lead_guards(std::size_t element_bytes) {
  return kLineBytes / static_cast<int>(element_bytes);
}
int buffered_stride(int span, std::size_t element_bytes) {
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

std::vector<SweepPlan> plan_for(const AggregationOptions& o) {
  return o.mgm_neighbours == 1 ? sgm_plan(o.paths) : mgm_plan(o.paths, o.mgm_neighbours);
}

// One neighbour's smoothness term at slot k: min(Lq(d), Lq(d ± 1) + P1, min Lq + P2) − min Lq.
// `q` points at slot 0 of Lq aligned to p's window, with valid guards at −1 and span.
template <class L>
inline std::int16_t smoothness(const L* q, int k, std::int16_t q_min, std::int16_t p1,
                               std::int16_t jump) {
  const auto near = static_cast<std::int16_t>(std::min(q[k - 1], q[k + 1]) + p1);
  return static_cast<std::int16_t>(std::min(std::min<std::int16_t>(q[k], near), jump) - q_min);
}

// The kernels are flat loops over the span (a multiple of 8) that GCC vectorises with SSE2
// lanes; __restrict spares the run-time alias checks. L is the type L is stored in.

// The SGM recursion with one neighbour, fused with the running total of the sweep's passes
// (`First`: the total starts here): L = C + smoothness; returns min_k L.
template <bool First, class L, class T>
inline std::int16_t sgm_update(const L* __restrict q, std::int16_t q_min,
                               const std::uint8_t* __restrict cost, std::int16_t p1,
                               std::int16_t p2, int span, L* __restrict out, T* __restrict total) {
  const auto jump = static_cast<std::int16_t>(q_min + p2);
  std::int16_t lowest = kernels::kUnreachable;
  for (int k = 0; k < span; ++k) {
    const auto v = static_cast<std::int16_t>(cost[k] + smoothness(q, k, q_min, p1, jump));
    out[k] = static_cast<L>(v);
    total[k] = static_cast<T>(First ? v : total[k] + v);
    lowest = std::min(lowest, v);
  }
  return lowest;
}

// MGM: adds one neighbour's smoothness term into `acc` (`First`: acc starts here).
template <bool First, class L>
inline void add_smoothness(const L* __restrict q, std::int16_t q_min, std::int16_t p1,
                           std::int16_t p2, int span, std::int16_t* __restrict acc) {
  const auto jump = static_cast<std::int16_t>(q_min + p2);
  for (int k = 0; k < span; ++k) {
    const std::int16_t t = smoothness(q, k, q_min, p1, jump);
    acc[k] = First ? t : static_cast<std::int16_t>(acc[k] + t);
  }
}

// MGM: L = C + the rounded mean of `Count` neighbours' terms (a compile-time divisor, so the
// division vectorises as a multiply-high), fused with the sweep's total; returns min_k L.
template <int Count, bool First, class L, class T>
inline std::int16_t mgm_finish(const std::uint8_t* __restrict cost,
                               const std::int16_t* __restrict acc, int span, L* __restrict out,
                               T* __restrict total) {
  std::int16_t lowest = kernels::kUnreachable;
  for (int k = 0; k < span; ++k) {
    std::int16_t v = cost[k];
    if constexpr (Count > 0) v = static_cast<std::int16_t>(v + (acc[k] + Count / 2) / Count);
    out[k] = static_cast<L>(v);
    total[k] = static_cast<T>(First ? v : total[k] + v);
    lowest = std::min(lowest, v);
  }
  return lowest;
}

template <bool First, class L, class T>
inline std::int16_t mgm_finish_any(int count, const std::uint8_t* cost, const std::int16_t* acc,
                                   int span, L* out, T* total) {
  switch (count) {
    case 0: return mgm_finish<0, First>(cost, acc, span, out, total);
    case 1: return mgm_finish<1, First>(cost, acc, span, out, total);
    case 2: return mgm_finish<2, First>(cost, acc, span, out, total);
    case 3: return mgm_finish<3, First>(cost, acc, span, out, total);
    default: return mgm_finish<4, First>(cost, acc, span, out, total);
  }
}

// Shared by the groups of one phase: a lock per line, how many groups have added the line,
// and whether S already holds a value for it from an earlier phase (the first group to
// finish a line writes it, the others add).
struct LineLocks {
  LineLocks(std::size_t lines, int groups, bool earlier_phase, const RowConsumer* consume,
            std::uint8_t* narrow_sums)
      : locks(lines),
        added(lines, 0),
        groups(groups),
        earlier_phase(earlier_phase),
        consume(consume),
        narrow_sums(narrow_sums) {}
  std::vector<std::mutex> locks;
  std::vector<int> added;
  const int groups;
  const bool earlier_phase;
  const RowConsumer* const consume;  // null: keep every line in S
  // Where the lines wait for their last group, when their partial sums fit a byte (see
  // narrow_partial_sums); null: in S.
  std::uint8_t* const narrow_sums;
};

// A group of passes that share a scan order, run by one thread over the whole image: its line
// buffers stay in that core's cache. Each finished line is added into S under the line's lock;
// the sums are exact (they cannot saturate, see check_aggregation_options), so the order in
// which groups add does not change them. With a row consumer, the last group to finish a row
// hands the row's sums over instead of storing them. L is the type L is stored in, T that of
// the group's line totals (bytes where the sum of its passes fits one: byte_line_totals).
template <class L, class T>
class GroupRunner {
 public:
  GroupRunner(const SweepPlan& plan, const CostVolume& costs, const DisparityWindows& windows,
              const AggregationOptions& options, AggregatedVolume& out, LineLocks& locks,
              ProgressCounter& progress)
      : plan_(plan),
        costs_(costs),
        windows_(windows),
        out_(out),
        locks_(locks),
        progress_(progress),
        argmins_(options.pass_argmins),
        p1_(static_cast<std::int16_t>(options.p1)),
        p2_(static_cast<std::int16_t>(options.p2)),
        span_(costs.span),
        stride_(buffered_stride(costs.span, sizeof(L))),
        lines_(plan.order.row_major ? costs.height : costs.width),
        length_(plan.order.row_major ? costs.width : costs.height),
        buffers_(plan.passes.size()),
        minima_(plan.passes.size()),
        line_total_(static_cast<std::size_t>(length_) * span_),
        scratch_(span_, stride_) {
    plan_forward_passes();
    for (std::size_t p = 0; p < plan.passes.size(); ++p) {
      along_line_only_.push_back(plan.passes[p].along_line_only());
      one_line_.push_back(plan.passes[p].one_line());
      const std::size_t vectors = plan.passes[p].buffered_vectors(length_);
      // Two leads of guards more than the vectors take: one to align the first slot 0, one
      // after the last vector. The kernels write slots only: the guards stay kUnreachable.
      buffers_[p].assign(vectors * stride_ + 2 * kLead, kUnreachable<L>);
      const auto address = reinterpret_cast<std::uintptr_t>(buffers_[p].data());
      origin_.push_back(kLead + (kLineBytes - address % kLineBytes) % kLineBytes / sizeof(L));
      minima_[p].assign(vectors, 0);
    }
  }

  static constexpr int kLead = lead_guards(sizeof(L));

  void run() {
    for (int line = 0; line < lines_; ++line) {
      begin_line(line);
      run_line(line);
      commit_line(line);
      progress_.advance();
    }
  }

 private:
  struct Scratch {
    Scratch(int span, int stride)
        : shifted(kMaxFusedPasses, std::vector<L>(stride, kUnreachable<L>)), acc(span) {}
    std::vector<std::vector<L>> shifted;  // neighbours re-aligned to p's window
    std::vector<std::int16_t> acc;
  };

  struct Pixel {
    int x, y;
    std::size_t index;
  };

  Pixel pixel_at(int position, int line) const {
    const ScanOrder& s = plan_.order;
    const int a = s.row_major ? position : line, b = s.row_major ? line : position;
    const int x = s.sx > 0 ? a : costs_.width - 1 - a;
    const int y = s.sy > 0 ? b : costs_.height - 1 - b;
    return {x, y, windows_.index(x, y)};
  }

  // Where L_r of (position, line) is kept: a ring of kRing lines, one line (PassPlan::one_line)
  // or a ring of kRing pixels for a pass along the line only.
  std::size_t vector_index(std::size_t pass, int line, int position) const {
    if (along_line_only_[pass]) return static_cast<std::size_t>(position % kRing);
    if (one_line_[pass]) return static_cast<std::size_t>(position);
    return static_cast<std::size_t>(line % kRing) * length_ + position;
  }
  L* slots(std::size_t pass, int line, int position) {
    return buffers_[pass].data() + origin_[pass] + vector_index(pass, line, position) * stride_;
  }
  std::int16_t& minimum(std::size_t pass, int line, int position) {
    return minima_[pass][vector_index(pass, line, position)];
  }
  T* total_at(int position) { return line_base_ + position * line_step_; }

  // Re-aligns neighbour q's L vector to p's window (only with per-pixel bounds).
  const L* aligned(const L* q, int shift, std::vector<L>& buf) {
    if (shift == 0) return q;
    L* dst = buf.data() + kGuard;
    const int n = span_;  // a local: a byte store may alias span_
    for (int k = -1; k <= n; ++k) {
      const int src = k + shift;
      dst[k] = src >= 0 && src < n ? q[src] : kUnreachable<L>;
    }
    return dst;
  }

  // L_r(p) for one pass at (position, line) into its buffer, added into `total` (`first`: the
  // total starts with it); returns the slot of its minimum.
  std::uint16_t update_pass(std::size_t p, const PassPlan& pass, int position, int line,
                            const Pixel& px, T* total, bool first) {
    const std::uint8_t* cost = costs_.at(px.x, px.y);
    L* out = slots(p, line, position);
    const int lo = windows_.uniform ? 0 : windows_.lo[px.index];
    const bool sgm = pass.neighbours.size() == 1;
    int used = 0;
    const L* single = nullptr;
    std::int16_t single_min = 0;
    for (const Neighbour& n : pass.neighbours) {
      const int qpos = position + n.along, qline = line + n.across;
      if (qpos < 0 || qpos >= length_ || qline < 0) continue;
      const int shift = windows_.uniform ? 0 : lo - windows_.lo[pixel_at(qpos, qline).index];
      const L* lq = aligned(slots(p, qline, qpos), shift, scratch_.shifted[used]);
      const std::int16_t q_min = minimum(p, qline, qpos);
      if (sgm)
        single = lq, single_min = q_min;
      else if (used == 0)
        add_smoothness<true>(lq, q_min, p1_, p2_, span_, scratch_.acc.data());
      else
        add_smoothness<false>(lq, q_min, p1_, p2_, span_, scratch_.acc.data());
      ++used;
    }
    std::int16_t lowest;
    if (single)  // plain SGM away from the border
      lowest = first ? sgm_update<true>(single, single_min, cost, p1_, p2_, span_, out, total)
                     : sgm_update<false>(single, single_min, cost, p1_, p2_, span_, out, total);
    else  // MGM averages the neighbours' terms; a border pixel those it has (none: L = C)
      lowest = first ? mgm_finish_any<true>(used, cost, scratch_.acc.data(), span_, out, total)
                     : mgm_finish_any<false>(used, cost, scratch_.acc.data(), span_, out, total);
    minimum(p, line, position) = lowest;
    return argmins_ ? kernels::first_slot_of(out, lowest, span_) : 0;
  }

  // The passes that scan forward along the line, and whether they can run fused: all plain
  // SGM, each with its one neighbour at `along` offsets within [lowest_along, highest_along].
  void plan_forward_passes() {
    fusable_ = true;
    for (std::size_t p = 0; p < plan_.passes.size(); ++p) {
      const PassPlan& pass = plan_.passes[p];
      if (pass.backwards) continue;
      forward_.push_back(p);
      fusable_ &= pass.neighbours.size() == 1;
      for (const Neighbour& n : pass.neighbours) {
        lowest_along_ = std::min(lowest_along_, n.along);
        highest_along_ = std::max(highest_along_, n.along);
      }
    }
    fusable_ &= !forward_.empty() && forward_.size() <= kMaxFusedPasses;
  }

  bool fused_at(int position, int line) const {
    return fusable_ && position + lowest_along_ >= 0 && position + highest_along_ < length_ &&
           (line > 0 || !plan_.needs_previous_line);
  }

  template <int R>
  void fused_kernel(const L* const* q, const std::int16_t* q_min, const std::uint8_t* cost,
                    L* const* out, std::int16_t* lowest, T* total, bool accumulate) {
    if constexpr (std::is_same_v<L, std::uint8_t>)
      kernels::sgm_fused<R>(q, q_min, cost, p1_, p2_, span_, out, lowest, total, accumulate, wide_);
    else
      kernels::sgm_fused<R>(q, q_min, cost, p1_, p2_, span_, out, lowest, total, accumulate);
  }

  std::uint16_t first_slot_of(const L* v, std::int16_t value) const {
#ifdef DIASTEREO_WIDE_KERNELS
    if constexpr (std::is_same_v<L, std::uint8_t>) {
      if (wide_ == 64) return kernels::first_slot_of_avx512(v, value, span_);
      if (wide_ == 32) return kernels::first_slot_of_avx2(v, value, span_);
    }
#endif
    return kernels::first_slot_of(v, value, span_);
  }

  // Where a forward pass of the fused kernel reads and writes along one line: the buffer
  // indices (vector_index) of position 0, so that a pixel's are a couple of additions (the
  // general lookup, per pass and pixel, was a tenth of the aggregation's time).
  struct FusedCursor {
    L* buffer;
    std::int16_t* minima;
    std::uint16_t* best;  // the pass's plane of AggregatedVolume::pass_best
    std::size_t out_line, q_line;
    int along;
    bool ring;  // along the line only: vector_index is the position modulo kRing

    std::size_t out_index(int position) const {
      return ring ? static_cast<std::size_t>(position % kRing) : out_line + position;
    }
    std::size_t q_index(int position) const {
      return ring ? static_cast<std::size_t>((position + along + kRing) % kRing)
                  : q_line + position + along;
    }
  };

  void prepare_cursors(int line) {
    for (std::size_t i = 0; i < forward_.size(); ++i) {
      const std::size_t p = forward_[i];
      const Neighbour& n = plan_.passes[p].neighbours[0];
      FusedCursor& c = cursors_[i];
      c.buffer = buffers_[p].data() + origin_[p];
      c.minima = minima_[p].data();
      c.best = argmins_ ? out_.pass_best.data() + static_cast<std::size_t>(plan_.passes[p].index) *
                                                      costs_.width * costs_.height
                        : nullptr;
      c.ring = along_line_only_[p] != 0;
      c.along = n.along;
      // Lines before the first are never read (fused_at): the index is then unused.
      const int q_line = std::max(0, line + n.across);
      const bool one_line = one_line_[p] != 0;
      c.out_line = one_line ? 0 : static_cast<std::size_t>(line % kRing) * length_;
      c.q_line = one_line ? 0 : static_cast<std::size_t>(q_line % kRing) * length_;
    }
  }

  // All forward SGM passes of one interior pixel in one loop over the slots.
  void update_fused(int position, int line, const Pixel& px, bool accumulate) {
    const L* q[kMaxFusedPasses];
    std::int16_t q_min[kMaxFusedPasses], lowest[kMaxFusedPasses];
    L* out[kMaxFusedPasses];
    const int lo = windows_.uniform ? 0 : windows_.lo[px.index];
    const int r = static_cast<int>(forward_.size());
    for (int i = 0; i < r; ++i) {
      const FusedCursor& c = cursors_[i];
      const std::size_t qi = c.q_index(position);
      q[i] = c.buffer + qi * stride_;
      if (!windows_.uniform) {
        const Neighbour& n = plan_.passes[forward_[i]].neighbours[0];
        const int shift = lo - windows_.lo[pixel_at(position + n.along, line + n.across).index];
        q[i] = aligned(q[i], shift, scratch_.shifted[i]);
      }
      q_min[i] = c.minima[qi];
      out[i] = c.buffer + c.out_index(position) * stride_;
    }
    const std::uint8_t* cost = costs_.at(px.x, px.y);
    T* total = total_at(position);
    switch (r) {
      case 1: fused_kernel<1>(q, q_min, cost, out, lowest, total, accumulate); break;
      case 2: fused_kernel<2>(q, q_min, cost, out, lowest, total, accumulate); break;
      case 3: fused_kernel<3>(q, q_min, cost, out, lowest, total, accumulate); break;
      case 4: fused_kernel<4>(q, q_min, cost, out, lowest, total, accumulate); break;
      case 5: fused_kernel<5>(q, q_min, cost, out, lowest, total, accumulate); break;
      default: fused_kernel<6>(q, q_min, cost, out, lowest, total, accumulate); break;
    }
    for (int i = 0; i < r; ++i) {
      const FusedCursor& c = cursors_[i];
      c.minima[c.out_index(position)] = lowest[i];
      if (argmins_) c.best[px.index] = first_slot_of(out[i], lowest[i]);
    }
  }

  // The general case (border pixels, MGM, more passes than the fused kernel takes).
  void update_one_by_one(int position, int line, const Pixel& px, bool accumulate) {
    bool first = !accumulate;
    for (std::size_t p : forward_) {
      store_best(plan_.passes[p], px,
                 update_pass(p, plan_.passes[p], position, line, px, total_at(position), first));
      first = false;
    }
  }

  void store_best(const PassPlan& pass, const Pixel& px, std::uint16_t slot) {
    if (!argmins_) return;
    out_.pass_best[static_cast<std::size_t>(pass.index) * costs_.width * costs_.height + px.index] =
        slot;
  }

  // Computes the group's passes over one line into their buffers and the line's total.
  void run_line(int line) {
    bool accumulate = false;  // whether line_total_ holds a first pass yet
    for (std::size_t p = 0; p < plan_.passes.size(); ++p) {
      const PassPlan& pass = plan_.passes[p];
      if (!pass.backwards) continue;
      for (int position = length_ - 1; position >= 0; --position) {
        const Pixel px = pixel_at(position, line);
        store_best(pass, px,
                   update_pass(p, pass, position, line, px, total_at(position), !accumulate));
      }
      accumulate = true;
    }
    if (forward_.empty()) return;
    if (fusable_) prepare_cursors(line);
    int begin = 0, end = 0;  // the positions the fused line loop takes (none: general path)
    if (fusable_ && windows_.uniform && (line > 0 || !plan_.needs_previous_line)) {
      begin = std::min(length_, std::max(0, -lowest_along_));  // a line shorter than the reach
      end = std::max(begin, length_ - std::max(0, highest_along_));
    }
    run_positions(line, 0, begin, accumulate);
    if (begin < end) fused_line(line, begin, end, accumulate);
    run_positions(line, std::max(begin, end), length_, accumulate);
  }

  // Positions [begin, end) of a line one at a time: the fused kernel where it applies, else
  // pass by pass.
  void run_positions(int line, int begin, int end, bool accumulate) {
    for (int position = begin; position < end; ++position) {
      const Pixel px = pixel_at(position, line);
      if (position + kPrefetchAhead < length_) {
        const Pixel ahead = pixel_at(position + kPrefetchAhead, line);
        prefetch(costs_.at(ahead.x, ahead.y), span_, false);
      }
      if (direct_ && position + kDirectAhead < length_)
        prefetch(total_at(position + kDirectAhead), span_, true);
      if (fused_at(position, line))
        update_fused(position, line, px, accumulate);
      else
        update_one_by_one(position, line, px, accumulate);
    }
  }

  void fused_line(int line, int begin, int end, bool accumulate) {
    switch (forward_.size()) {
      case 1: fused_line<1>(line, begin, end, accumulate); break;
      case 2: fused_line<2>(line, begin, end, accumulate); break;
      case 3: fused_line<3>(line, begin, end, accumulate); break;
      case 4: fused_line<4>(line, begin, end, accumulate); break;
      case 5: fused_line<5>(line, begin, end, accumulate); break;
      default: fused_line<6>(line, begin, end, accumulate); break;
    }
  }

  // update_fused over the interior positions [begin, end) of a line with the same window
  // everywhere, its pointers stepped from one pixel to the next: the per-pixel lookups of
  // the cursors, the pixel and its window were a fifth of the fused path's time. The same
  // values as update_fused, position after position.
  template <int R>
  void fused_line(int line, int begin, int end, bool accumulate) {
    L* q[R];  // not const: the ring passes' q and out trade places
    L* out[R];
    std::int16_t* q_min_at[R];
    std::int16_t* min_at[R];
    std::uint16_t* best_at[R];
    for (int i = 0; i < R; ++i) {
      const FusedCursor& c = cursors_[i];
      const std::size_t qi = c.q_index(begin), oi = c.out_index(begin);
      q[i] = c.buffer + qi * stride_, out[i] = c.buffer + oi * stride_;
      q_min_at[i] = c.minima + qi, min_at[i] = c.minima + oi;
    }
    const Pixel first = pixel_at(begin, line);
    // Along a line the pixel index moves by the same step everywhere (±1 on rows, ±width on
    // columns).
    const std::ptrdiff_t step = end - begin > 1
                                    ? static_cast<std::ptrdiff_t>(pixel_at(begin + 1, line).index) -
                                          static_cast<std::ptrdiff_t>(first.index)
                                    : 0;
    for (int i = 0; i < R; ++i) best_at[i] = argmins_ ? cursors_[i].best + first.index : nullptr;
    const std::uint8_t* cost = costs_.at(first.x, first.y);
    const std::ptrdiff_t cost_step = step * span_;
    T* total = total_at(begin);
    for (int position = begin; position < end; ++position) {
      if (position + kPrefetchAhead < length_)
        prefetch(cost + kPrefetchAhead * cost_step, span_, false);
      if (direct_ && position + kDirectAhead < length_)
        prefetch(total + kDirectAhead * line_step_, span_, true);
      std::int16_t q_min[R], lowest[R];
      for (int i = 0; i < R; ++i) q_min[i] = *q_min_at[i];
      fused_kernel<R>(q, q_min, cost, out, lowest, total, accumulate);
      for (int i = 0; i < R; ++i) {
        *min_at[i] = lowest[i];
        if (argmins_) best_at[i][0] = first_slot_of(out[i], lowest[i]), best_at[i] += step;
        if (cursors_[i].ring) {  // the two vectors swap roles (vector_index)
          std::swap(q[i], out[i]);
          std::swap(q_min_at[i], min_at[i]);
        } else {
          q[i] += stride_, out[i] += stride_;
          ++q_min_at[i], ++min_at[i];
        }
      }
      cost += cost_step;
      total += line_step_;
    }
  }

  std::size_t lock_of(int line) const {
    const Pixel first = pixel_at(0, line);
    return plan_.order.row_major ? first.y : first.x;
  }

  // Where the line's total goes: the group's own line, or straight into the waiting sums when
  // this group is the first to reach the row. It then holds the row's lock until the row is
  // done, so that a group arriving later adds after it (it waits only where the sweeps
  // meet). Saves copying each row's totals once (the waiting sums are bytes, as the totals).
  void begin_line(int line) {
    line_base_ = line_total_.data(), line_step_ = span_, direct_ = false;
    if constexpr (std::is_same_v<T, std::uint8_t>) {
      if (!locks_.narrow_sums || locks_.groups < 2 || locks_.earlier_phase ||
          !plan_.order.row_major)
        return;
      const std::size_t lock = lock_of(line);
      std::unique_lock<std::mutex> guard(locks_.locks[lock]);
      if (locks_.added[lock] > 0) return;
      claim_ = std::move(guard);
      direct_ = true;
      line_base_ = locks_.narrow_sums + pixel_at(0, line).index * span_;
      line_step_ = plan_.order.sx > 0 ? span_ : -static_cast<std::ptrdiff_t>(span_);
    }
  }

  // Adds the line's total into S: the first group to finish the line writes it. The last one,
  // given a consumer, hands the line over instead.
  void commit_line(int line) {
    const std::size_t lock = lock_of(line);
    if (direct_) {  // written in place; this group is not the last (locks_.groups ≥ 2)
      ++locks_.added[lock];
      claim_.unlock();
      return;
    }
    bool stored, last;
    {
      std::lock_guard<std::mutex> guard(locks_.locks[lock]);
      stored = locks_.earlier_phase || locks_.added[lock] > 0;
      last = ++locks_.added[lock] == locks_.groups;
      if (!(last && locks_.consume)) {
        add_line_into_sums(line, stored);
        return;
      }
    }
    // No other group touches this row of S any more: it is read without the lock.
    hand_over_row(line, pixel_at(0, line).y, stored);
  }

  void add_line_into_sums(int line, bool stored) {
    if (locks_.narrow_sums)
      add_line_into(line, stored, locks_.narrow_sums);
    else
      add_line_into(line, stored, out_.sum.data());
  }

  // The i-th position of a line in the order its pixels lie in memory: S and the waiting sums
  // are streamed forwards, which the hardware prefetchers follow best (a backward sweep's
  // rows were read backwards, pixel by pixel: 12 % of the aggregation's time waited there).
  int in_memory_order(int i) const {
    const bool backwards = plan_.order.row_major ? plan_.order.sx < 0 : plan_.order.sy < 0;
    return backwards ? length_ - 1 - i : i;
  }

  template <class S>
  void add_line_into(int line, bool stored, S* sums) {
    for (int i = 0; i < length_; ++i) {
      const int position = in_memory_order(i);
      S* __restrict sum = sums + pixel_at(position, line).index * span_;
      if (i + kCommitAhead < length_)
        prefetch(sums + pixel_at(in_memory_order(i + kCommitAhead), line).index * span_,
                 span_ * sizeof(S), true);
      const T* __restrict total = total_at(position);
      // Two loops rather than one with a condition inside, and the span in a local (a byte
      // store may alias span_): GCC vectorises these.
      const int n = span_;
      if (stored)
        for (int k = 0; k < n; ++k) sum[k] = static_cast<S>(sum[k] + total[k]);
      else
        for (int k = 0; k < n; ++k) sum[k] = static_cast<S>(total[k]);
    }
  }

  // The row's final sums, in x order, to the consumer (rows only).
  void hand_over_row(int line, int y, bool stored) {
    if (row_.empty()) row_.resize(static_cast<std::size_t>(length_) * span_);
    if (!stored)
      gather_row<std::int16_t>(line, nullptr);
    else if (locks_.narrow_sums)
      gather_row(line, locks_.narrow_sums);
    else
      gather_row<std::int16_t>(line, out_.sum.data());
    (*locks_.consume)({y, row_.data(), &out_, omp_get_thread_num()});
  }

  // row_ in x order = the line's total + the stored partial sums (none: null).
  template <class S>
  void gather_row(int line, const S* sums) {
    for (int i = 0; i < length_; ++i) {
      const int position = in_memory_order(i);
      const Pixel px = pixel_at(position, line);
      std::int16_t* dst = row_.data() + static_cast<std::size_t>(px.x) * span_;
      const T* total = total_at(position);
      if (!sums) {
        std::copy(total, total + span_, dst);
        continue;
      }
      const S* sum = sums + px.index * span_;
      if (i + kCommitAhead < length_)
        prefetch(sums + pixel_at(in_memory_order(i + kCommitAhead), line).index * span_,
                 span_ * sizeof(S), false);
      const int n = span_;
      for (int k = 0; k < n; ++k) dst[k] = static_cast<std::int16_t>(sum[k] + total[k]);
    }
  }

  const SweepPlan& plan_;
  const CostVolume& costs_;
  const DisparityWindows& windows_;
  AggregatedVolume& out_;
  LineLocks& locks_;
  ProgressCounter& progress_;
  const bool argmins_;  // AggregationOptions::pass_argmins
  const std::int16_t p1_, p2_;
  const int span_, stride_, lines_, length_;
  std::vector<std::vector<L>> buffers_;            // per pass: vector_index × stride
  std::vector<std::size_t> origin_;                // per pass: slot 0 of vector 0, aligned
  std::vector<std::uint8_t> along_line_only_;      // per pass: no neighbour on another line
  std::vector<std::uint8_t> one_line_;             // per pass: PassPlan::one_line
  std::vector<std::vector<std::int16_t>> minima_;  // per pass: one per vector_index
  std::vector<T> line_total_;                      // Σ of the group's passes, length × span
  T* line_base_ = nullptr;              // the current line's total at position 0 (begin_line)
  std::ptrdiff_t line_step_ = 0;        // … and from one position to the next
  bool direct_ = false;                 // the total goes straight into the waiting sums
  std::unique_lock<std::mutex> claim_;  // the current row's lock, held while direct_
  std::vector<std::int16_t> row_;       // a finished row handed to the consumer, x × span
  Scratch scratch_;
  std::vector<std::size_t> forward_;           // indices of the passes that scan forward
  FusedCursor cursors_[kMaxFusedPasses] = {};  // the fused passes' on the current line
  bool fusable_ = false;
  int lowest_along_ = 0, highest_along_ = 0;
  const int wide_ = wide_register_bytes(simd_level());  // the byte kernel's register width
};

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

}  // namespace

void check_aggregation_options(const AggregationOptions& o, int max_cost) {
  const bool mgm = o.mgm_neighbours > 1;
  if (o.mgm_neighbours < 1 || o.mgm_neighbours > 4)
    throw_usage_error("MGM neighbours must be 1 (plain SGM) to 4, got ", o.mgm_neighbours);
  if (mgm && o.paths != 4 && o.paths != 8)
    throw_usage_error("MGM runs 4 or 8 paths (s2p's passes), got ", o.paths,
                      "; use --paths 4 or 8 with --mgm");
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

namespace {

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

int waiting_sum_bytes(const AggregationOptions& options, int max_cost, int threads) {
  return waiting_bytes(split_into_groups(plan_for(options), threads), options, max_cost, true);
}

void aggregate_costs_by_row(const CostVolume& costs, const DisparityWindows& windows,
                            const AggregationOptions& options, const RowConsumer& consume,
                            const Execution& execution) {
  aggregate(costs, windows, options, execution, &consume);
}

}  // namespace diastereo::stereo
