#include "diastereo/rpc/fit.hpp"

#include <Eigen/Core>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "diastereo/core/error.hpp"

namespace diastereo::rpc {
namespace {

// Singular values below this fraction of the largest are treated as zero. A (nearly) affine
// camera makes the fit rank-deficient: (N, D) → (N + x·Q, D + Q) for any quadratic Q leaves
// x·D − N (nearly) unchanged, so 9 singular values are as small as the camera's departure from
// affine — for a 512-px pushbroom scene they run 1e-6, 1e-10, then 1e-13, just above rounding.
// Solving along the weakest ones amplifies rounding into denominator terms that make poles
// (a 1e-14 threshold does). Dropping a direction of relative size τ costs at most about τ of
// the normalised residual: with 1e-10 that is ~1e-6 px even on a 20000-px image, far inside the
// 0.01 px goal, and rounding is amplified at most ~1e6 times. Dropped directions get the
// minimum-norm solution, which keeps the denominator near 1.
constexpr double kRelativeSingularThreshold = 1e-10;
constexpr int kTerms = 20;
constexpr int kUnknowns = 2 * kTerms - 1;  // the denominator's constant term is fixed to 1

std::string describe(const GeoPoint& g) {
  return cat("ground point (lon ", g.lon, ", lat ", g.lat, ", h ", g.h, ")");
}

void check_range(double min, double max, const char* name) {
  if (!std::isfinite(min) || !std::isfinite(max))
    throw_usage_error("fit_rpc: the ground volume's ", name, " range [", min, ", ", max,
                      "] is not finite");
  if (!(min < max))
    throw_usage_error("fit_rpc: the ground volume's ", name, " range [", min, ", ", max,
                      "] is empty; expected ", name, "_min < ", name, "_max");
}

void check_volume(const GroundVolume& v) {
  check_range(v.lon_min, v.lon_max, "lon");
  check_range(v.lat_min, v.lat_max, "lat");
  if (v.h_min == v.h_max)
    throw_usage_error("fit_rpc: the ground volume has one height (", v.h_min,
                      " m); an RPC needs a height range to learn how the image moves with "
                      "height: give h_min < h_max spanning the scene's heights");
  check_range(v.h_min, v.h_max, "h");
  if (v.lat_min < -90 || v.lat_max > 90)
    throw_usage_error("fit_rpc: latitudes [", v.lat_min, ", ", v.lat_max,
                      "] leave [-90, 90] degrees");
}

void check_at_least(int value, int minimum, const char* name) {
  if (value < minimum)
    throw_usage_error("fit_rpc: option ", name, " is ", value, "; expected at least ", minimum);
}

void check_options(const FitOptions& o) {
  check_at_least(o.grid_xy, 4, "grid_xy");
  check_at_least(o.grid_h, 4, "grid_h");
  check_at_least(o.check_grid_xy, 1, "check_grid_xy");
  check_at_least(o.check_grid_h, 1, "check_grid_h");
  check_at_least(o.iterations, 1, "iterations");
  if (!std::isfinite(o.regularization) || o.regularization < 0)
    throw_usage_error("fit_rpc: option regularization is ", o.regularization,
                      "; expected a finite number >= 0");
}

// Position k of n along [min, max]: grid nodes include both ends, cell centres neither.
double node(double min, double max, int k, int n) {
  return min + (max - min) * k / (n - 1);
}
double cell_centre(double min, double max, int k, int n) {
  return min + (max - min) * (k + 0.5) / n;
}

std::vector<GeoPoint> lattice(const GroundVolume& v, int n_xy, int n_h, bool nodes) {
  const auto at = [nodes](double min, double max, int k, int n) {
    return nodes ? node(min, max, k, n) : cell_centre(min, max, k, n);
  };
  std::vector<GeoPoint> points;
  points.reserve(static_cast<std::size_t>(n_xy) * n_xy * n_h);
  for (int ih = 0; ih < n_h; ++ih)
    for (int ilat = 0; ilat < n_xy; ++ilat)
      for (int ilon = 0; ilon < n_xy; ++ilon)
        points.push_back({at(v.lon_min, v.lon_max, ilon, n_xy),
                          at(v.lat_min, v.lat_max, ilat, n_xy), at(v.h_min, v.h_max, ih, n_h)});
  return points;
}

std::vector<Point2> sample_camera(const CameraFunction& camera,
                                  const std::vector<GeoPoint>& ground) {
  std::vector<Point2> pixels;
  pixels.reserve(ground.size());
  for (const GeoPoint& g : ground) {
    const Point2 p = camera(g);
    if (!std::isfinite(p.x) || !std::isfinite(p.y))
      throw_input_error("fit_rpc: the camera function returned the non-finite image point (", p.x,
                        ", ", p.y, ") at ", describe(g),
                        "; expected finite (x, y) everywhere in the ground volume");
    pixels.push_back(p);
  }
  return pixels;
}

void set_ground_normalisation(RpcModel& m, const GroundVolume& v) {
  m.lon_offset = 0.5 * (v.lon_min + v.lon_max);
  m.lat_offset = 0.5 * (v.lat_min + v.lat_max);
  m.alt_offset = 0.5 * (v.h_min + v.h_max);
  m.lon_scale = 0.5 * (v.lon_max - v.lon_min);
  m.lat_scale = 0.5 * (v.lat_max - v.lat_min);
  m.alt_scale = 0.5 * (v.h_max - v.h_min);
}

void set_image_normalisation(RpcModel& m, const std::vector<Point2>& pixels,
                             const std::vector<GeoPoint>& ground) {
  const auto [x_lo, x_hi] = std::minmax_element(
      pixels.begin(), pixels.end(), [](const Point2& a, const Point2& b) { return a.x < b.x; });
  const auto [y_lo, y_hi] = std::minmax_element(
      pixels.begin(), pixels.end(), [](const Point2& a, const Point2& b) { return a.y < b.y; });
  if (x_lo->x == x_hi->x || y_lo->y == y_hi->y)
    throw_input_error("fit_rpc: the camera maps the whole ground volume onto one ",
                      x_lo->x == x_hi->x ? "column" : "row",
                      " (first point: ", describe(ground.front()),
                      "); expected an image that spans both axes");
  m.col_offset = 0.5 * (x_lo->x + x_hi->x);
  m.row_offset = 0.5 * (y_lo->y + y_hi->y);
  m.col_scale = 0.5 * (x_hi->x - x_lo->x);
  m.row_scale = 0.5 * (y_hi->y - y_lo->y);
}

double dot(const Polynomial& a, const Polynomial& b) {
  double s = 0;
  for (int i = 0; i < kTerms; ++i) s += a[i] * b[i];
  return s;
}

std::vector<Polynomial> ground_terms(const RpcModel& m, const std::vector<GeoPoint>& ground) {
  std::vector<Polynomial> terms;
  terms.reserve(ground.size());
  for (const GeoPoint& g : ground)
    terms.push_back(monomials((g.lon - m.lon_offset) / m.lon_scale,
                              (g.lat - m.lat_offset) / m.lat_scale,
                              (g.h - m.alt_offset) / m.alt_scale));
  return terms;
}

// The inverse polynomials take normalised (row, col, alt) with col as L and row as P
// (docs/design/rectification.md §1.3).
std::vector<Polynomial> image_terms(const RpcModel& m, const std::vector<Point2>& pixels,
                                    const std::vector<GeoPoint>& ground) {
  std::vector<Polynomial> terms;
  terms.reserve(pixels.size());
  for (std::size_t i = 0; i < pixels.size(); ++i)
    terms.push_back(monomials((pixels[i].x - m.col_offset) / m.col_scale,
                              (pixels[i].y - m.row_offset) / m.row_scale,
                              (ground[i].h - m.alt_offset) / m.alt_scale));
  return terms;
}

// min ‖A c − b‖² by SVD of the column-equilibrated A: equilibration makes the relative
// singular-value threshold meaningful whatever the scale of each unknown.
Eigen::VectorXd solve_least_squares(Eigen::MatrixXd a, const Eigen::VectorXd& b) {
  Eigen::VectorXd column_scale(a.cols());
  for (Eigen::Index j = 0; j < a.cols(); ++j) {
    const double norm = a.col(j).norm();
    column_scale(j) = norm > 0 ? 1.0 / norm : 1.0;
  }
  a = a * column_scale.asDiagonal();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
  svd.setThreshold(kRelativeSingularThreshold);
  return column_scale.asDiagonal() * svd.solve(b);
}

struct Ratio {
  Polynomial num{}, den{};
};

// One solve of Σ wᵢ²(tᵢ·D(mᵢ) − N(mᵢ))² + n·λ·Σ c² over the 39 unknowns [N₀…N₁₉, D₁…D₁₉]
// with D₀ = 1: linear because the target multiplies the denominator instead of dividing.
Ratio solve_ratio(const std::vector<Polynomial>& terms, const std::vector<double>& targets,
                  const std::vector<double>& weights, double regularization) {
  const auto n = static_cast<Eigen::Index>(terms.size());
  const bool regularized = regularization > 0;
  const Eigen::Index rows = n + (regularized ? kUnknowns - 1 : 0);
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(rows, kUnknowns);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(rows);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Polynomial& m = terms[i];
    const double w = weights[i], t = targets[i];
    for (int k = 0; k < kTerms; ++k) a(i, k) = w * m[k];
    for (int k = 1; k < kTerms; ++k) a(i, kTerms + k - 1) = -w * t * m[k];
    b(i) = w * t;  // the fixed D₀ = 1 moves to the right-hand side
  }
  if (regularized) {
    // Every unknown but the numerator's constant term, which only sets the mean.
    const double r = std::sqrt(static_cast<double>(n) * regularization);
    for (Eigen::Index k = 1; k < kUnknowns; ++k) a(n + k - 1, k) = r;
  }
  const Eigen::VectorXd c = solve_least_squares(std::move(a), b);
  Ratio ratio;
  for (int k = 0; k < kTerms; ++k) ratio.num[k] = c(k);
  ratio.den[0] = 1.0;
  for (int k = 1; k < kTerms; ++k) ratio.den[k] = c(kTerms + k - 1);
  return ratio;
}

// 1/D at every sample, or nothing when D is not positive somewhere: the weights would then
// amplify the equations next to a pole, so the previous solution is kept.
std::vector<double> inverse_denominators(const Polynomial& den,
                                         const std::vector<Polynomial>& terms) {
  std::vector<double> weights;
  weights.reserve(terms.size());
  for (const Polynomial& m : terms) {
    const double d = dot(den, m);
    if (!(d > 0) || !std::isfinite(1.0 / d)) return {};
    weights.push_back(1.0 / d);
  }
  return weights;
}

// Iteratively reweighted: dividing x·D − N by D turns the algebraic residual into the
// residual of the ratio itself, x − N/D (Tao & Hu 2001).
Ratio fit_ratio(const std::vector<Polynomial>& terms, const std::vector<double>& targets,
                const FitOptions& options) {
  std::vector<double> weights(terms.size(), 1.0);
  Ratio ratio = solve_ratio(terms, targets, weights, options.regularization);
  for (int it = 1; it < options.iterations; ++it) {
    weights = inverse_denominators(ratio.den, terms);
    if (weights.empty()) break;
    ratio = solve_ratio(terms, targets, weights, options.regularization);
  }
  return ratio;
}

void require_no_pole(const Polynomial& den, const std::vector<Polynomial>& terms,
                     const char* name) {
  for (const Polynomial& m : terms)
    if (!(dot(den, m) > 0))
      throw_runtime_error("fit_rpc: the fitted denominator ", name,
                          " changes sign inside the ground volume (a pole); expected a "
                          "smooth camera, or try a larger FitOptions::regularization");
}

template <class Distance>
FitResiduals residuals(std::size_t count, Distance&& distance) {
  FitResiduals r;
  double sum_sq = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const double d = distance(i);
    if (!(d <= r.max_px)) r.max_px = d;  // unlike std::max, lets a NaN through
    sum_sq += d * d;
  }
  r.points = static_cast<int>(count);
  r.rms_px = count ? std::sqrt(sum_sq / static_cast<double>(count)) : 0.0;
  return r;
}

FitResiduals projection_residuals(const RpcModel& m, const std::vector<GeoPoint>& ground,
                                  const std::vector<Point2>& pixels) {
  return residuals(ground.size(),
                   [&](std::size_t i) { return distance(project(m, ground[i]), pixels[i]); });
}

// Metres per degree of longitude and latitude at `lat` on the WGS84 ellipsoid.
Point2 metres_per_degree(double lat) {
  constexpr double a = 6378137.0, f = 1 / 298.257223563, e2 = f * (2 - f);
  const double phi = lat * std::numbers::pi / 180, s = std::sin(phi);
  const double w = std::sqrt(1 - e2 * s * s);
  const double prime_vertical = a / w, meridian = a * (1 - e2) / (w * w * w);
  return {prime_vertical * std::cos(phi) * std::numbers::pi / 180,
          meridian * std::numbers::pi / 180};
}

FitResiduals inverse_residuals_m(const RpcModel& m, const std::vector<GeoPoint>& ground,
                                 const std::vector<Point2>& pixels) {
  LocalizeOptions direct;
  direct.use_inverse_coefficients = true;
  return residuals(ground.size(), [&](std::size_t i) {
    const Localization l = localize(m, pixels[i], ground[i].h, direct);
    const Point2 k = metres_per_degree(ground[i].lat);
    return std::hypot((l.lon - ground[i].lon) * k.x, (l.lat - ground[i].lat) * k.y);
  });
}

std::vector<double> normalised(const std::vector<GeoPoint>& ground, double GeoPoint::*field,
                               double offset, double scale) {
  std::vector<double> out;
  out.reserve(ground.size());
  for (const GeoPoint& g : ground) out.push_back((g.*field - offset) / scale);
  return out;
}

std::vector<double> normalised(const std::vector<Point2>& pixels, double Point2::*field,
                               double offset, double scale) {
  std::vector<double> out;
  out.reserve(pixels.size());
  for (const Point2& p : pixels) out.push_back((p.*field - offset) / scale);
  return out;
}

void fit_ground_to_image(RpcModel& m, const std::vector<Polynomial>& terms,
                         const std::vector<Point2>& pixels, const FitOptions& options) {
  const Ratio col =
      fit_ratio(terms, normalised(pixels, &Point2::x, m.col_offset, m.col_scale), options);
  const Ratio row =
      fit_ratio(terms, normalised(pixels, &Point2::y, m.row_offset, m.row_scale), options);
  m.col_num = col.num, m.col_den = col.den;
  m.row_num = row.num, m.row_den = row.den;
}

void fit_image_to_ground(RpcModel& m, const std::vector<Polynomial>& terms,
                         const std::vector<GeoPoint>& ground, const FitOptions& options) {
  const Ratio lon =
      fit_ratio(terms, normalised(ground, &GeoPoint::lon, m.lon_offset, m.lon_scale), options);
  const Ratio lat =
      fit_ratio(terms, normalised(ground, &GeoPoint::lat, m.lat_offset, m.lat_scale), options);
  m.inverse = InverseCoefficients{lon.num, lon.den, lat.num, lat.den};
}

}  // namespace

FitResult fit_rpc(const CameraFunction& camera, const GroundVolume& volume,
                  const FitOptions& options) {
  if (!camera) throw_usage_error("fit_rpc: the camera function is empty");
  check_volume(volume);
  check_options(options);

  const std::vector<GeoPoint> fit_ground = lattice(volume, options.grid_xy, options.grid_h, true);
  const std::vector<GeoPoint> check_ground =
      lattice(volume, options.check_grid_xy, options.check_grid_h, false);
  const std::vector<Point2> fit_pixels = sample_camera(camera, fit_ground);
  const std::vector<Point2> check_pixels = sample_camera(camera, check_ground);

  FitResult result;
  RpcModel& m = result.model;
  set_ground_normalisation(m, volume);
  set_image_normalisation(m, fit_pixels, fit_ground);

  const std::vector<Polynomial> fit_terms = ground_terms(m, fit_ground);
  const std::vector<Polynomial> check_terms = ground_terms(m, check_ground);
  fit_ground_to_image(m, fit_terms, fit_pixels, options);
  for (const auto* terms : {&fit_terms, &check_terms}) {
    require_no_pole(m.col_den, *terms, "col_den");
    require_no_pole(m.row_den, *terms, "row_den");
  }
  result.fit = projection_residuals(m, fit_ground, fit_pixels);
  result.check = projection_residuals(m, check_ground, check_pixels);

  if (options.fit_inverse) {
    const std::vector<Polynomial> fit_image = image_terms(m, fit_pixels, fit_ground);
    const std::vector<Polynomial> check_image = image_terms(m, check_pixels, check_ground);
    fit_image_to_ground(m, fit_image, fit_ground, options);
    for (const auto* terms : {&fit_image, &check_image}) {
      require_no_pole(m.inverse->lon_den, *terms, "lon_den");
      require_no_pole(m.inverse->lat_den, *terms, "lat_den");
    }
    result.inverse_check_m = inverse_residuals_m(m, check_ground, check_pixels);
  }
  validate(m, "fit_rpc");
  return result;
}

}  // namespace diastereo::rpc
