#pragma once
// The engine of the aggregation (private to src/stereo, included by aggregation.cpp alone): a
// GroupRunner runs one group of passes of a sweep plan (sweep_plan.hpp) over the cost volume,
// line by line, with the SIMD kernels of sgm_kernels.hpp, and adds its totals into the sums
// (or hands finished rows over). Kept in the one translation unit that runs it, so that its
// templates inline as they did in a single file.

#include <omp.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <mutex>
#include <vector>

#include "diastereo/core/error.hpp"
#include "diastereo/core/progress.hpp"
#include "diastereo/core/simd.hpp"
#include "diastereo/stereo/aggregation.hpp"
#include "sgm_kernels.hpp"
#include "sweep_plan.hpp"

namespace diastereo::stereo::sweep {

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

inline void prefetch(const void* p, std::size_t bytes, bool for_writing) {
  const char* c = static_cast<const char*>(p);
  for (std::size_t o = 0; o < bytes; o += 64) {
    if (for_writing)
      __builtin_prefetch(c + o, 1);
    else
      __builtin_prefetch(c + o, 0);
  }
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

}  // namespace diastereo::stereo::sweep
