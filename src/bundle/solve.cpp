// Gauss-Newton over image shifts and ground points, the points eliminated by the Schur
// complement (docs/design/bundle-adjustment.md §2).

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "diastereo/bundle/bundle.hpp"
#include "diastereo/core/error.hpp"

namespace diastereo::bundle {
namespace {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat23 = Eigen::Matrix<double, 2, 3>;

constexpr double kMetresPerDegree = 111319.49;  // on the equator; scaled by cos(lat) in lon
// While solving, the gauge is held by pinning image 0's shift (kFixedWeight) and one component
// of another image's (kGaugeWeight) at their targets; the targets are then moved to the gauge
// of least correction (choose_gauge) and the solve polished there.
constexpr double kFixedWeight = 1e12;
constexpr double kGaugeWeight = 1e6;
constexpr double kShiftPrior = 1e-6;  // keeps an unobserved shift at 0

struct Ground {
  double lon = 0, lat = 0, h = 0;
};

// Residual pixel − (P(X) + t) and its Jacobian in (east, north, up) metres; false where the
// model cannot project the point.
bool observe(const rpc::RpcModel& model, const Ground& g, const Vec2& shift, const Point2& pixel,
             Vec2& r, Mat23& J) {
  rpc::ProjectionJacobian d;
  const Point2 p = rpc::project(model, {g.lon, g.lat, g.h}, &d);
  if (!std::isfinite(p.x) || !std::isfinite(p.y)) return false;
  const double m_lat = kMetresPerDegree, m_lon = kMetresPerDegree * std::cos(g.lat * M_PI / 180);
  r = Vec2(pixel.x - p.x - shift.x(), pixel.y - p.y - shift.y());
  J << d.dx_dlon / m_lon, d.dx_dlat / m_lat, d.dx_dh, d.dy_dlon / m_lon, d.dy_dlat / m_lat, d.dy_dh;
  return true;
}

void move(Ground& g, const Vec3& step) {
  g.lon += step.x() / (kMetresPerDegree * std::cos(g.lat * M_PI / 180));
  g.lat += step.y() / kMetresPerDegree;
  g.h += step.z();
}

// The track's ground point for fixed shifts: localized from its first observation, then
// Gauss-Newton on the point alone. False when it does not converge to a finite point.
bool intersect(const std::vector<rpc::RpcModel>& rpcs, const std::vector<Vec2>& shifts,
               const Track& track, double altitude, Ground& g) {
  const Observation& first = track.front();
  const Vec2& t = shifts[first.image];
  const rpc::Localization start =
      rpc::localize(rpcs[first.image], {first.pixel.x - t.x(), first.pixel.y - t.y()}, altitude);
  if (!start.converged) return false;
  g = {start.lon, start.lat, altitude};
  for (int it = 0; it < 8; ++it) {
    Eigen::Matrix3d V = Eigen::Matrix3d::Identity() * 1e-9;
    Vec3 b = Vec3::Zero();
    for (const Observation& o : track) {
      Vec2 r;
      Mat23 J;
      if (!observe(rpcs[o.image], g, shifts[o.image], o.pixel, r, J)) return false;
      V += J.transpose() * J;
      b += J.transpose() * r;
    }
    const Vec3 step = V.ldlt().solve(b);
    move(g, step);
    if (step.norm() < 1e-6) break;
  }
  return std::isfinite(g.lon) && std::isfinite(g.lat) && std::isfinite(g.h);
}

// The unit image direction in which `image` moves when a ground point slides along the
// reference's line of sight: what a common height shift of all points does to it.
Vec2 parallax_direction(const rpc::RpcModel& reference, const rpc::RpcModel& image,
                        const Ground& g) {
  rpc::ProjectionJacobian a, b;
  rpc::project(reference, {g.lon, g.lat, g.h}, &a);
  rpc::project(image, {g.lon, g.lat, g.h}, &b);
  Eigen::Matrix2d A;
  A << a.dx_dlon, a.dx_dlat, a.dy_dlon, a.dy_dlat;
  const Eigen::Vector2d ground_per_m = -A.inverse() * Vec2(a.dx_dh, a.dy_dh);
  const Vec2 d(b.dx_dlon * ground_per_m.x() + b.dx_dlat * ground_per_m.y() + b.dx_dh,
               b.dy_dlon * ground_per_m.x() + b.dy_dlat * ground_per_m.y() + b.dy_dh);
  return d.norm() > 1e-9 ? Vec2(d / d.norm()) : Vec2::Zero();
}

struct State {
  std::vector<Vec2> shifts;
  std::vector<Ground> points;
  std::vector<char> active;
  Vec2 pinned = Vec2::Zero();  // image 0's shift while solving
  double gauge_pinned = 0;     // gauge · shift of the gauge image
};

// One Gauss-Newton step over every active track; returns the largest shift update.
double step(const std::vector<rpc::RpcModel>& rpcs, const std::vector<Track>& tracks, int reference,
            int gauge_image, const Vec2& gauge, State& s) {
  const int n = static_cast<int>(rpcs.size());
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(2 * n);
  for (int k = 0; k < n; ++k) {
    const double w = k == reference ? kFixedWeight : kShiftPrior;
    S.block<2, 2>(2 * k, 2 * k) += w * Eigen::Matrix2d::Identity();
    rhs.segment<2>(2 * k) -= w * (k == reference ? Vec2(s.shifts[k] - s.pinned) : s.shifts[k]);
  }
  if (gauge_image >= 0) {
    S.block<2, 2>(2 * gauge_image, 2 * gauge_image) += kGaugeWeight * gauge * gauge.transpose();
    rhs.segment<2>(2 * gauge_image) -=
        kGaugeWeight * gauge * (gauge.dot(s.shifts[gauge_image]) - s.gauge_pinned);
  }
  struct Block {
    Eigen::Matrix3d V_inv;
    Vec3 b;
    std::vector<Mat23> J;
  };
  std::vector<Block> blocks(tracks.size());
  for (std::size_t p = 0; p < tracks.size(); ++p) {
    if (!s.active[p]) continue;
    Block& blk = blocks[p];
    Eigen::Matrix3d V = Eigen::Matrix3d::Identity() * 1e-9;
    blk.b = Vec3::Zero();
    for (const Observation& o : tracks[p]) {
      Vec2 r;
      Mat23 J;
      if (!observe(rpcs[o.image], s.points[p], s.shifts[o.image], o.pixel, r, J)) {
        s.active[p] = 0;
        break;
      }
      blk.J.push_back(J);
      V += J.transpose() * J;
      blk.b += J.transpose() * r;
      S.block<2, 2>(2 * o.image, 2 * o.image) += Eigen::Matrix2d::Identity();
      rhs.segment<2>(2 * o.image) += r;
    }
    if (!s.active[p]) continue;
    blk.V_inv = V.inverse();
    for (std::size_t i = 0; i < tracks[p].size(); ++i) {
      const int ki = tracks[p][i].image;
      const Mat23 WiV = blk.J[i] * blk.V_inv;
      rhs.segment<2>(2 * ki) -= WiV * blk.b;
      for (std::size_t j = 0; j < tracks[p].size(); ++j)
        S.block<2, 2>(2 * ki, 2 * tracks[p][j].image) -= WiV * blk.J[j].transpose();
    }
  }
  const Eigen::VectorXd delta = S.ldlt().solve(rhs);
  double largest = 0;
  for (int k = 0; k < n; ++k) {
    s.shifts[k] += delta.segment<2>(2 * k);
    largest = std::max(largest, delta.segment<2>(2 * k).norm());
  }
  for (std::size_t p = 0; p < tracks.size(); ++p) {
    if (!s.active[p]) continue;
    Vec3 b = blocks[p].b;
    for (std::size_t i = 0; i < tracks[p].size(); ++i)
      b -= blocks[p].J[i].transpose() * delta.segment<2>(2 * tracks[p][i].image);
    move(s.points[p], blocks[p].V_inv * b);
  }
  return largest;
}

// The largest residual of each track (infinity for inactive ones).
std::vector<double> worst_residuals(const std::vector<rpc::RpcModel>& rpcs,
                                    const std::vector<Track>& tracks, const State& s) {
  std::vector<double> worst(tracks.size(), INFINITY);
  for (std::size_t p = 0; p < tracks.size(); ++p) {
    if (!s.active[p]) continue;
    double w = 0;
    for (const Observation& o : tracks[p]) {
      Vec2 r;
      Mat23 J;
      if (!observe(rpcs[o.image], s.points[p], s.shifts[o.image], o.pixel, r, J)) {
        w = INFINITY;
        break;
      }
      w = std::max(w, r.norm());
    }
    worst[p] = w;
  }
  return worst;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Per-image and overall RMS residual of the active tracks, their points intersected anew for
// `shifts`.
void residual_rms(const std::vector<rpc::RpcModel>& rpcs, const std::vector<Track>& tracks,
                  const std::vector<char>& active, const std::vector<Vec2>& shifts, double altitude,
                  std::vector<double>& per_image, double& overall) {
  std::vector<double> sum(rpcs.size(), 0);
  std::vector<std::size_t> count(rpcs.size(), 0);
  double total = 0;
  std::size_t total_count = 0;
  for (std::size_t p = 0; p < tracks.size(); ++p) {
    Ground g;
    if (!active[p] || !intersect(rpcs, shifts, tracks[p], altitude, g)) continue;
    for (const Observation& o : tracks[p]) {
      Vec2 r;
      Mat23 J;
      if (!observe(rpcs[o.image], g, shifts[o.image], o.pixel, r, J)) continue;
      sum[o.image] += r.squaredNorm(), ++count[o.image];
      total += r.squaredNorm(), ++total_count;
    }
  }
  per_image.assign(rpcs.size(), 0);
  for (std::size_t k = 0; k < rpcs.size(); ++k)
    per_image[k] = count[k] ? std::sqrt(sum[k] / count[k]) : 0;
  overall = total_count ? std::sqrt(total / total_count) : 0;
}

// How image k moves per metre of ground translation (east, north, up) at g: 2 × 3, px/m.
Mat23 image_motion(const rpc::RpcModel& model, const Ground& g) {
  Vec2 r;
  Mat23 J;
  if (!observe(model, g, Vec2::Zero(), {0, 0}, r, J)) return Mat23::Zero();
  return J;
}

// The active tracks' centre: median longitude, latitude and height of their points.
Ground centre_of(const State& s) {
  std::vector<double> lon, lat, h;
  for (std::size_t p = 0; p < s.points.size(); ++p)
    if (s.active[p])
      lon.push_back(s.points[p].lon), lat.push_back(s.points[p].lat), h.push_back(s.points[p].h);
  return {median(lon), median(lat), median(h)};
}

// height − DEM at every active track the DEM covers.
std::vector<double> dem_differences(const State& s, const GroundHeight& dem) {
  std::vector<double> d;
  for (std::size_t p = 0; p < s.points.size(); ++p) {
    if (!s.active[p]) continue;
    if (const auto h = dem(s.points[p].lon, s.points[p].lat)) d.push_back(s.points[p].h - *h);
  }
  return d;
}

// The ground translation δ (east, north, up in metres) of the gauge: a translation moves every
// point by δ and leaves every observation as it was when image k's shift becomes t_k − J_k δ.
// δ minimises Σ_k sqrt(|t_k − J_k δ|² + ε²) (iteratively reweighted least squares from the
// least-squares start), with δ_up fixed at `up` when given (the DEM's).
Vec3 choose_gauge(const std::vector<Vec2>& shifts, const std::vector<Mat23>& motion,
                  std::optional<double> up, double epsilon) {
  const std::size_t n = shifts.size();
  std::vector<double> weight(n, 1.0);
  Vec3 delta = Vec3::Zero();
  for (int it = 0; it < 200; ++it) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Vec3 b = Vec3::Zero();
    for (std::size_t k = 0; k < n; ++k) {
      A += weight[k] * motion[k].transpose() * motion[k];
      b += weight[k] * motion[k].transpose() * shifts[k];
    }
    Vec3 next;
    if (up) {  // δ_up known: solve for (east, north) only
      const Eigen::Matrix2d A2 = A.topLeftCorner<2, 2>();
      const Vec2 b2 = b.head<2>() - A.topRightCorner<2, 1>() * *up;
      const Vec2 en = A2.ldlt().solve(b2);
      next = Vec3(en.x(), en.y(), *up);
    } else {
      next = A.ldlt().solve(b);
    }
    const double change = (next - delta).norm();
    delta = next;
    for (std::size_t k = 0; k < n; ++k)
      weight[k] = 1 / std::sqrt((shifts[k] - motion[k] * delta).squaredNorm() + epsilon * epsilon);
    if (it > 0 && change < 1e-9) break;
  }
  return std::isfinite(delta.norm()) ? delta : Vec3::Zero();
}

void solve_rounds(const std::vector<rpc::RpcModel>& rpcs, const std::vector<Track>& tracks,
                  int gauge_image, const Vec2& gauge, int iterations, State& s) {
  for (int it = 0; it < iterations; ++it)
    if (step(rpcs, tracks, 0, gauge_image, gauge, s) < 1e-5) break;
}

}  // namespace

Solution solve_shifts(const std::vector<rpc::RpcModel>& rpcs, const std::vector<Track>& tracks,
                      double altitude, const SolveOptions& options, const GroundHeight& dem) {
  const int n = static_cast<int>(rpcs.size());
  if (n < 2) throw_usage_error("bundle adjustment needs two images or more, got ", n);
  State s;
  s.shifts.assign(n, Vec2::Zero());
  s.points.resize(tracks.size());
  s.active.assign(tracks.size(), 0);
  for (std::size_t p = 0; p < tracks.size(); ++p)
    s.active[p] =
        tracks[p].size() >= 2 && intersect(rpcs, s.shifts, tracks[p], altitude, s.points[p]);

  // The solve's own gauge: image 0 pinned, and the component of the first other image with a
  // measurable parallax along it; choose_gauge moves both pins afterwards.
  int gauge_image = -1;
  Vec2 gauge = Vec2::Zero();
  std::size_t first_active = 0;
  while (first_active < tracks.size() && !s.active[first_active]) ++first_active;
  if (first_active < tracks.size())
    for (int k = 1; k < n && gauge_image < 0; ++k) {
      gauge = parallax_direction(rpcs[0], rpcs[k], s.points[first_active]);
      if (gauge.norm() > 0) gauge_image = k;
    }
  // The heights against the DEM with the input RPCs: every track intersected with no shift.
  std::vector<double> dem_before;
  if (dem) dem_before = dem_differences(s, dem);

  for (int round = 0; round < options.rounds; ++round) {
    solve_rounds(rpcs, tracks, gauge_image, gauge, options.iterations, s);
    const std::vector<double> worst = worst_residuals(rpcs, tracks, s);
    std::vector<double> finite;
    for (double w : worst)
      if (std::isfinite(w)) finite.push_back(w);
    const double limit = std::max(options.min_outlier_px, 4 * 1.4826 * median(finite));
    for (std::size_t p = 0; p < tracks.size(); ++p)
      if (s.active[p] && !(worst[p] <= limit)) s.active[p] = 0;
  }

  Solution out;
  out.tracks = tracks.size();
  for (std::size_t p = 0; p < tracks.size(); ++p)
    if (s.active[p]) ++out.inlier_tracks, out.multi_image_tracks += tracks[p].size() >= 3;
  if (out.inlier_tracks < options.min_tracks)
    throw_input_error("bundle adjustment: ", out.inlier_tracks, " consistent tie point tracks of ",
                      tracks.size(), ", fewer than the ", options.min_tracks,
                      " needed; the images may not overlap, or differ too much to match");

  // The gauge: the ground translation that anchors the heights to the DEM (its median) and
  // otherwise corrects the images least, then the solve polished with the pins moved there.
  const Ground centre = centre_of(s);
  std::vector<Mat23> motion;
  for (const rpc::RpcModel& m : rpcs) motion.push_back(image_motion(m, centre));
  Vec3 delta = choose_gauge(s.shifts, motion, std::nullopt, options.gauge_epsilon_px);
  // With a DEM, δ_up makes the median height − DEM zero where the points will be once moved
  // by δ's horizontal part; the two are settled together in a few rounds (slopes couple them).
  for (int round = 0; dem && round < 4; ++round) {
    std::vector<double> d;
    for (std::size_t p = 0; p < tracks.size(); ++p) {
      if (!s.active[p]) continue;
      Ground g = s.points[p];
      move(g, Vec3(delta.x(), delta.y(), 0));
      if (const auto h = dem(g.lon, g.lat)) d.push_back(g.h - *h);
    }
    if (d.empty()) break;
    delta = choose_gauge(s.shifts, motion, -median(d), options.gauge_epsilon_px);
  }
  for (int k = 0; k < n; ++k) s.shifts[k] -= motion[k] * delta;
  for (std::size_t p = 0; p < tracks.size(); ++p)
    if (s.active[p]) move(s.points[p], delta);
  s.pinned = s.shifts[0];
  if (gauge_image >= 0) s.gauge_pinned = gauge.dot(s.shifts[gauge_image]);
  solve_rounds(rpcs, tracks, gauge_image, gauge, options.iterations, s);

  if (dem) {
    DemAnchor a;
    a.before_m = dem_before.empty() ? 0.0 : median(dem_before);
    std::vector<double> after = dem_differences(s, dem);
    a.tracks = after.size();
    if (!after.empty()) {
      a.after_m = median(after);
      for (double& v : after) v = std::abs(v - a.after_m);
      a.mad_m = 1.4826 * median(after);
    }
    out.dem = a;
  }
  std::vector<double> before, after;
  residual_rms(rpcs, tracks, s.active, std::vector<Vec2>(n, Vec2::Zero()), altitude, before,
               out.rms_before_px);
  residual_rms(rpcs, tracks, s.active, s.shifts, altitude, after, out.rms_after_px);
  out.shifts.resize(n);
  for (int k = 0; k < n; ++k) {
    out.shifts[k].dx_px = s.shifts[k].x();
    out.shifts[k].dy_px = s.shifts[k].y();
    out.shifts[k].rms_before_px = before[k];
    out.shifts[k].rms_after_px = after[k];
  }
  for (std::size_t p = 0; p < tracks.size(); ++p)
    if (s.active[p])
      for (const Observation& o : tracks[p]) ++out.shifts[o.image].observations;
  return out;
}

rpc::RpcModel corrected(const rpc::RpcModel& model, double dx_px, double dy_px,
                        const std::string& reference) {
  rpc::RpcModel out = model;
  out.col_offset += dx_px;
  out.row_offset += dy_px;
  rpc::ImageCorrection c{dx_px, dy_px, reference};
  if (model.correction) c.dx_px += model.correction->dx_px, c.dy_px += model.correction->dy_px;
  out.correction = c;
  return out;
}

}  // namespace diastereo::bundle
