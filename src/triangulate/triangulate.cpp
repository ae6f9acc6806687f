#include "diastereo/triangulate/triangulate.hpp"

#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <string>

#include "diastereo/core/error.hpp"
#include "diastereo/io/crs.hpp"

namespace diastereo::triangulate {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

enum class Outcome { None, Trimmed, OutsideRoi, NotConverged, EpipolarRejected, OutsideCrs, Kept };

struct RowCounts {
  std::int64_t by_outcome[7] = {};
};

bool inside_roi(const Point2& p, const match::Box& roi) {
  const double x = std::round(p.x), y = std::round(p.y);
  return x >= roi.x && y >= roi.y && x <= roi.x + roi.width && y <= roi.y + roi.height;
}

class RowTriangulator {
 public:
  RowTriangulator(const ImageF& disparity, const PairGeometry& g, const TriangulationOptions& o,
                  RectifiedPoints& out)
      : disparity_(disparity),
        geometry_(g),
        options_(o),
        out_(out),
        left_inverse_(g.h_left.inverse()),
        right_inverse_(g.h_right.inverse()),
        to_crs_("EPSG:4326", "EPSG:" + std::to_string(out.epsg)) {}

  // Each row starts from the RPC's altitude offset and then from its previous point, so the
  // result depends on the row only, not on the thread that ran it.
  void run(int v, RowCounts& counts) {
    HeightStart start{geometry_.left_rpc.alt_offset};
    for (int u = 0; u < disparity_.width(); ++u) {
      const Outcome outcome = triangulate_pixel(u, v, start);
      ++counts.by_outcome[static_cast<int>(outcome)];
    }
  }

 private:
  Outcome triangulate_pixel(int u, int v, HeightStart& start) {
    const float d = disparity_(u, v);
    if (!std::isfinite(d)) return Outcome::None;
    const int trim = options_.border_trim;
    if (u < trim || v < trim || u >= disparity_.width() - trim || v >= disparity_.height() - trim)
      return Outcome::Trimmed;
    const Point2 p = left_inverse_.apply({double(u), double(v)});
    if (options_.left_roi && !inside_roi(p, *options_.left_roi)) return Outcome::OutsideRoi;
    const Point2 q = right_inverse_.apply({u - double(d), double(v)});
    const HeightSolution s =
        solve_height(geometry_.left_rpc, geometry_.right_rpc, p, q, start, options_.solver);
    if (!s.converged) return Outcome::NotConverged;
    start = {s.h, s.lon, s.lat};
    out_.epipolar_error(u, v) = static_cast<float>(s.epipolar_error_px);
    if (!(s.epipolar_error_px <= options_.max_epipolar_error_px)) return Outcome::EpipolarRejected;
    double x = s.lon, y = s.lat;
    if (!to_crs_.forward(x, y)) return Outcome::OutsideCrs;
    out_.height(u, v) = static_cast<float>(s.h);
    out_.x(u, v) = x;
    out_.y(u, v) = y;
    return Outcome::Kept;
  }

  const ImageF& disparity_;
  const PairGeometry& geometry_;
  const TriangulationOptions& options_;
  RectifiedPoints& out_;
  Homography left_inverse_, right_inverse_;
  io::CrsTransform to_crs_;  // PROJ objects are not shared between threads
};

void check_options(const TriangulationOptions& o) {
  if (o.border_trim < 0) throw_usage_error("--border-trim must be >= 0, got ", o.border_trim);
  if (!(o.max_epipolar_error_px > 0))
    throw_usage_error("--max-epipolar-error must be > 0 px, got ", o.max_epipolar_error_px);
  if (o.solver.max_iterations < 1 || !(o.solver.tolerance_m > 0))
    throw_usage_error("the height iteration needs max_iterations >= 1 and a tolerance > 0");
}

}  // namespace

int default_epsg(const rpc::RpcModel& left_rpc, const match::Box& roi) {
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

  Progress& progress = execution.progress_sink();
  std::atomic<int> rows_done{0};
  std::int64_t totals[7] = {};
  std::exception_ptr failure;
#pragma omp parallel num_threads(execution.resolved_threads())
  {
    RowTriangulator row(disparity, geometry, options, out);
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
    for (int k = 0; k < 7; ++k) totals[k] += counts.by_outcome[k];
  }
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
  return out;
}

}  // namespace diastereo::triangulate
