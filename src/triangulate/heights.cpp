#include "diastereo/triangulate/heights.hpp"

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <optional>
#include <string>

#include "diastereo/core/error.hpp"
#include "diastereo/io/crs.hpp"
#include "diastereo/triangulate/options.hpp"
#include "epipolar_grid.hpp"

namespace diastereo::triangulate {
namespace {

using rpc::HeightSolution;
using rpc::HeightStart;
using rpc::solve_height;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

enum class Outcome { None, Trimmed, OutsideRoi, NotConverged, EpipolarRejected, OutsideCrs, Kept };

struct RowCounts {
  std::int64_t by_outcome[7] = {};
  std::int64_t exact = 0;  // pixels the lattice sent to the exact solver
};

// A homography as plain numbers: applied to every pixel, without the checks of
// Homography::apply (a point on the line sent to infinity gives NaN, which fails later tests).
struct PlainHomography {
  explicit PlainHomography(const Homography& h) : m(h.row_major()) {}
  Point2 operator()(double x, double y) const {
    const double w = m[6] * x + m[7] * y + m[8];
    return {(m[0] * x + m[1] * y + m[2]) / w, (m[3] * x + m[4] * y + m[5]) / w};
  }
  std::array<double, 9> m;
};

bool inside_roi(const Point2& p, const Box& roi) {
  const double x = std::round(p.x), y = std::round(p.y);
  return x >= roi.x && y >= roi.y && x <= roi.x + roi.width && y <= roi.y + roi.height;
}

class RowTriangulator {
 public:
  RowTriangulator(const ImageF& disparity, const PairGeometry& g, const TriangulationOptions& o,
                  RectifiedPoints& out, const detail::EpipolarGrid* grid)
      : grid_(grid),
        disparity_(disparity),
        geometry_(g),
        options_(o),
        out_(out),
        left_inverse_(g.h_left.inverse()),
        right_inverse_(g.h_right.inverse()),
        epsg_(out.epsg) {}

  // Each row starts from the RPC's altitude offset and then from its previous point, so the
  // result depends on the row only, not on the thread that ran it.
  void run(int v, RowCounts& counts) {
    HeightStart start{geometry_.left_rpc.alt_offset};
    for (int u = 0; u < disparity_.width(); ++u) {
      const Outcome outcome = triangulate_pixel(u, v, start, counts);
      ++counts.by_outcome[static_cast<int>(outcome)];
    }
  }

 private:
  Outcome keep(int u, int v, double h, double x, double y, double error) {
    out_.epipolar_error(u, v) = static_cast<float>(error);
    if (!(error <= options_.max_epipolar_error_px)) return Outcome::EpipolarRejected;
    out_.height(u, v) = static_cast<float>(h);
    out_.x(u, v) = x;
    out_.y(u, v) = y;
    return Outcome::Kept;
  }

  Outcome triangulate_pixel(int u, int v, HeightStart& start, RowCounts& counts) {
    const float d = disparity_(u, v);
    if (!std::isfinite(d)) return Outcome::None;
    const int trim = options_.border_trim;
    if (u < trim || v < trim || u >= disparity_.width() - trim || v >= disparity_.height() - trim)
      return Outcome::Trimmed;
    const Point2 p = left_inverse_(u, v);
    if (options_.left_roi && !inside_roi(p, *options_.left_roi)) return Outcome::OutsideRoi;
    const Point2 q = right_inverse_(u - double(d), v);
    if (!std::isfinite(p.x + p.y + q.x + q.y)) return Outcome::NotConverged;
    if (grid_) {
      if (const auto c = grid_->solve(u, v, q, options_.solver.tolerance_m))
        return keep(u, v, c->h, c->x, c->y, c->epipolar_error_px);
      ++counts.exact;
    }
    const HeightSolution s =
        solve_height(geometry_.left_rpc, geometry_.right_rpc, p, q, start, options_.solver);
    if (!s.converged) return Outcome::NotConverged;
    start = {s.h, s.lon, s.lat};
    double x = s.lon, y = s.lat;
    // Made on first use: with the lattice most rows never need it, and PROJ takes milliseconds
    // to set one up.
    if (!to_crs_) to_crs_.emplace("EPSG:4326", "EPSG:" + std::to_string(epsg_));
    if (!to_crs_->forward(x, y)) {
      out_.epipolar_error(u, v) = static_cast<float>(s.epipolar_error_px);
      return Outcome::OutsideCrs;
    }
    return keep(u, v, s.h, x, y, s.epipolar_error_px);
  }

  const detail::EpipolarGrid* grid_;
  const ImageF& disparity_;
  const PairGeometry& geometry_;
  const TriangulationOptions& options_;
  RectifiedPoints& out_;
  PlainHomography left_inverse_, right_inverse_;
  int epsg_;
  std::optional<io::CrsTransform> to_crs_;  // PROJ objects are not shared between threads
};

// The checks of the option table (triangulate/options.hpp), for callers that hold the options
// alone.
void check_options(const TriangulationOptions& o) {
  TriangulateJob job;
  job.options = o;
  triangulate_options().validate(job);
}

// The heights the lattice must span: exact solutions on a sparse sample of the pixels, widened
// (pixels beyond still get the exact solver). Nothing when no sample converges.
std::optional<std::array<double, 2>> sampled_height_range(const ImageF& disparity,
                                                          const PairGeometry& g,
                                                          const TriangulationOptions& o,
                                                          int threads) {
  const PlainHomography left_inverse(g.h_left.inverse()), right_inverse(g.h_right.inverse());
  double lo = INFINITY, hi = -INFINITY;
  const int step = 16;
#pragma omp parallel for schedule(dynamic) reduction(min                 \
                                                     : lo) reduction(max \
                                                                     : hi) num_threads(threads)
  for (int v = 0; v < disparity.height(); v += step)
    for (int u = 0; u < disparity.width(); u += step) {
      const float d = disparity(u, v);
      if (!std::isfinite(d)) continue;
      const Point2 p = left_inverse(u, v), q = right_inverse(u - double(d), v);
      if (!std::isfinite(p.x + p.y + q.x + q.y)) continue;
      const HeightSolution s =
          solve_height(g.left_rpc, g.right_rpc, p, q, {g.left_rpc.alt_offset}, o.solver);
      if (s.converged) lo = std::min(lo, s.h), hi = std::max(hi, s.h);
    }
  if (!(lo <= hi)) return std::nullopt;
  const double widen = std::max(20.0, 0.2 * (hi - lo));
  return std::array<double, 2>{lo - widen, hi + widen};
}

}  // namespace

int default_epsg(const rpc::RpcModel& left_rpc, const Box& roi) {
  const rpc::Localization c =
      rpc::localize(left_rpc, {roi.x + roi.width / 2, roi.y + roi.height / 2}, left_rpc.alt_offset);
  if (!c.converged)
    throw_input_error(
        "left RPC: cannot localize the ROI centre to choose the UTM zone; give "
        "the output CRS explicitly");
  return io::utm_epsg_for(c.lon, c.lat);
}

RectifiedPoints triangulate_disparity(const ImageF& disparity, const PairGeometry& geometry,
                                      const TriangulationOptions& options,
                                      const Execution& execution) {
  check_options(options);
  if (options.epsg <= 0) throw_usage_error("triangulation: an output EPSG code is required");
  const int w = disparity.width(), h = disparity.height();
  RectifiedPoints out{ImageF(w, h, 1, NAN),
                      ImageF(w, h, 1, NAN),
                      Image<double>(w, h, 1, kNaN),
                      Image<double>(w, h, 1, kNaN),
                      {},
                      options.epsg};
  io::CrsTransform probe("EPSG:4326", "EPSG:" + std::to_string(options.epsg));  // fails early

  const auto lattice_start = std::chrono::steady_clock::now();
  std::optional<detail::EpipolarGrid> grid;
  if (!options.exact)
    if (const auto range =
            sampled_height_range(disparity, geometry, options, execution.resolved_threads()))
      grid.emplace(geometry, w, h, (*range)[0], (*range)[1], options.epsg,
                   execution.resolved_threads());

  const auto solve_start = std::chrono::steady_clock::now();
  out.lattice_seconds = std::chrono::duration<double>(solve_start - lattice_start).count();
  Progress& progress = execution.progress_sink();
  std::atomic<int> rows_done{0};
  std::int64_t exact_fallbacks = 0;
  std::int64_t totals[7] = {};
  std::exception_ptr failure;
#pragma omp parallel num_threads(execution.resolved_threads())
  {
    RowTriangulator row(disparity, geometry, options, out, grid ? &*grid : nullptr);
    RowCounts counts;
#pragma omp for schedule(dynamic, 4)
    for (int v = 0; v < h; ++v) {
      try {
        row.run(v, counts);
      } catch (...) {  // an exception must not leave an OpenMP thread
#pragma omp critical
        if (!failure) failure = std::current_exception();
      }
      progress.update(double(++rows_done) / h);
    }
#pragma omp critical
    {
      for (int k = 0; k < 7; ++k) totals[k] += counts.by_outcome[k];
      exact_fallbacks += counts.exact;
    }
  }
  out.solve_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - solve_start).count();
  if (failure) std::rethrow_exception(failure);
  TriangulationCounts& c = out.counts;
  c.pixels = std::int64_t{w} * h;
  c.trimmed = totals[int(Outcome::Trimmed)];
  c.outside_roi = totals[int(Outcome::OutsideRoi)];
  c.not_converged = totals[int(Outcome::NotConverged)];
  c.epipolar_rejected = totals[int(Outcome::EpipolarRejected)];
  c.outside_crs = totals[int(Outcome::OutsideCrs)];
  c.points = totals[int(Outcome::Kept)];
  c.with_disparity = c.pixels - totals[int(Outcome::None)];
  c.exact_fallbacks = grid ? exact_fallbacks : c.with_disparity - c.trimmed - c.outside_roi;
  return out;
}

}  // namespace diastereo::triangulate
