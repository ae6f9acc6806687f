#include "diastereo/rpc/model.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "diastereo/core/error.hpp"

namespace diastereo::rpc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Monomials {
  Polynomial value{}, d_lon{}, d_lat{}, d_h{};
};

// The 20 terms of the standard order and their partial derivatives at normalised (L, P, H).
Monomials monomials_with_derivatives(double L, double P, double H) {
  Monomials m;
  m.value = {1,         L,         P,         H,         L * P,     L * H,     P * H,
             L * L,     P * P,     H * H,     P * L * H, L * L * L, L * P * P, L * H * H,
             L * L * P, P * P * P, P * H * H, L * L * H, P * P * H, H * H * H};
  m.d_lon = {0, 1, 0, 0, P,         H, 0,     2 * L,     0,         0,
             P * H, 3 * L * L, P * P, H * H, 2 * L * P, 0, 0, 2 * L * H, 0, 0};
  m.d_lat = {0, 0, 1, 0, L,     0,         H, 0,     2 * P, 0,
             L * H, 0, 2 * L * P, 0, L * L, 3 * P * P, H * H, 0, 2 * P * H, 0};
  m.d_h = {0, 0, 0, 1, 0, L, P, 0, 0, 2 * H, P * L, 0, 0, 2 * L * H, 0, 0, 2 * P * H, L * L,
           P * P, 3 * H * H};
  return m;
}

double dot(const Polynomial& a, const Polynomial& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

// A ratio N/D and its derivatives with respect to the normalised ground coordinates.
struct Ratio {
  double value = kNaN, d_lon = kNaN, d_lat = kNaN, d_h = kNaN;
};

Ratio evaluate_ratio(const Polynomial& num, const Polynomial& den, const Monomials& m) {
  const double n = dot(num, m.value), d = dot(den, m.value);
  Ratio r;
  if (d == 0.0) return r;
  r.value = n / d;
  const auto derivative = [&](const Polynomial& dm) {
    return (dot(num, dm) * d - n * dot(den, dm)) / (d * d);
  };
  r.d_lon = derivative(m.d_lon);
  r.d_lat = derivative(m.d_lat);
  r.d_h = derivative(m.d_h);
  return r;
}

struct NormalisedImage {
  Ratio col, row;
};

NormalisedImage project_normalised(const RpcModel& model, double L, double P, double H) {
  const Monomials m = monomials_with_derivatives(L, P, H);
  return {evaluate_ratio(model.col_num, model.col_den, m),
          evaluate_ratio(model.row_num, model.row_den, m)};
}

void check_finite(double value, const std::string& source, const char* field) {
  if (!std::isfinite(value))
    throw_input_error(source, ": RPC field ", field, " is not a finite number (", value, ")");
}

void check_scale(double value, const std::string& source, const char* field) {
  check_finite(value, source, field);
  if (value == 0.0) throw_input_error(source, ": RPC field ", field, " is zero; expected a non-zero scale");
}

void check_polynomial(const Polynomial& p, const std::string& source, const char* field,
                      bool denominator) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!std::isfinite(p[i]))
      throw_input_error(source, ": RPC coefficient ", field, "[", i + 1, "] is not finite");
  if (denominator && std::all_of(p.begin(), p.end(), [](double c) { return c == 0.0; }))
    throw_input_error(source, ": RPC denominator ", field, " is all zeros");
}

}  // namespace

Polynomial monomials(double L, double P, double H) {
  return monomials_with_derivatives(L, P, H).value;
}

void validate(const RpcModel& m, const std::string& source) {
  check_finite(m.row_offset, source, "row_offset (LINE_OFF)");
  check_finite(m.col_offset, source, "col_offset (SAMP_OFF)");
  check_finite(m.lat_offset, source, "lat_offset (LAT_OFF)");
  check_finite(m.lon_offset, source, "lon_offset (LONG_OFF)");
  check_finite(m.alt_offset, source, "alt_offset (HEIGHT_OFF)");
  check_scale(m.row_scale, source, "row_scale (LINE_SCALE)");
  check_scale(m.col_scale, source, "col_scale (SAMP_SCALE)");
  check_scale(m.lat_scale, source, "lat_scale (LAT_SCALE)");
  check_scale(m.lon_scale, source, "lon_scale (LONG_SCALE)");
  check_scale(m.alt_scale, source, "alt_scale (HEIGHT_SCALE)");
  check_polynomial(m.row_num, source, "row_num (LINE_NUM_COEFF)", false);
  check_polynomial(m.row_den, source, "row_den (LINE_DEN_COEFF)", true);
  check_polynomial(m.col_num, source, "col_num (SAMP_NUM_COEFF)", false);
  check_polynomial(m.col_den, source, "col_den (SAMP_DEN_COEFF)", true);
  if (m.inverse) {
    check_polynomial(m.inverse->lon_num, source, "lon_num", false);
    check_polynomial(m.inverse->lon_den, source, "lon_den", true);
    check_polynomial(m.inverse->lat_num, source, "lat_num", false);
    check_polynomial(m.inverse->lat_den, source, "lat_den", true);
  }
}

Point2 project(const RpcModel& model, const GeoPoint& g, ProjectionJacobian* jacobian) {
  const double L = (g.lon - model.lon_offset) / model.lon_scale;
  const double P = (g.lat - model.lat_offset) / model.lat_scale;
  const double H = (g.h - model.alt_offset) / model.alt_scale;
  const NormalisedImage n = project_normalised(model, L, P, H);
  if (jacobian) {
    jacobian->dx_dlon = model.col_scale * n.col.d_lon / model.lon_scale;
    jacobian->dx_dlat = model.col_scale * n.col.d_lat / model.lat_scale;
    jacobian->dx_dh = model.col_scale * n.col.d_h / model.alt_scale;
    jacobian->dy_dlon = model.row_scale * n.row.d_lon / model.lon_scale;
    jacobian->dy_dlat = model.row_scale * n.row.d_lat / model.lat_scale;
    jacobian->dy_dh = model.row_scale * n.row.d_h / model.alt_scale;
  }
  return {model.col_scale * n.col.value + model.col_offset,
          model.row_scale * n.row.value + model.row_offset};
}

std::vector<Point2> project(const RpcModel& model, std::span<const GeoPoint> ground) {
  std::vector<Point2> out(ground.size());
  const auto count = static_cast<std::ptrdiff_t>(ground.size());
#pragma omp parallel for schedule(static) if (count > 4096)
  for (std::ptrdiff_t i = 0; i < count; ++i) out[i] = project(model, ground[i]);
  return out;
}

namespace {

// Normalised (L, P) from the image → ground coefficients, used directly or as a Newton start.
bool evaluate_inverse(const RpcModel& model, const Point2& pixel, double h, double& L, double& P) {
  const InverseCoefficients& inv = *model.inverse;
  const double row = (pixel.y - model.row_offset) / model.row_scale;
  const double col = (pixel.x - model.col_offset) / model.col_scale;
  const double H = (h - model.alt_offset) / model.alt_scale;
  // Column plays L and row plays P in these polynomials (docs/design/rectification.md §1.3).
  const Polynomial m = monomials(col, row, H);
  const double lon_den = dot(inv.lon_den, m), lat_den = dot(inv.lat_den, m);
  if (lon_den == 0.0 || lat_den == 0.0) return false;
  L = dot(inv.lon_num, m) / lon_den;
  P = dot(inv.lat_num, m) / lat_den;
  return std::isfinite(L) && std::isfinite(P);
}

// One Newton step of localization on the 2×2 system J·δ = −r, in normalised units.
struct NewtonStep {
  bool finite = false, invertible = false;
  double residual_norm = 0, residual_px = 0, dL = 0, dP = 0;
};

NewtonStep newton_step(const RpcModel& model, double L, double P, double H, double target_col,
                       double target_row) {
  const NormalisedImage n = project_normalised(model, L, P, H);
  const double rc = n.col.value - target_col, rr = n.row.value - target_row;
  NewtonStep s;
  s.residual_norm = std::hypot(rc, rr);
  s.residual_px = std::hypot(rc * model.col_scale, rr * model.row_scale);
  s.finite = std::isfinite(s.residual_norm);
  const double a = n.col.d_lon, b = n.col.d_lat, c = n.row.d_lon, d = n.row.d_lat;
  const double det = a * d - b * c;
  s.invertible = s.finite && std::isfinite(det) && det != 0.0;
  if (s.invertible) {
    s.dL = -(d * rc - b * rr) / det;
    s.dP = -(-c * rc + a * rr) / det;
  }
  return s;
}

}  // namespace

Localization localize(const RpcModel& model, const Point2& pixel, double h,
                      const LocalizeOptions& options) {
  const double target_col = (pixel.x - model.col_offset) / model.col_scale;
  const double target_row = (pixel.y - model.row_offset) / model.row_scale;
  const double H = (h - model.alt_offset) / model.alt_scale;
  Localization result;
  double L = 0.0, P = 0.0;  // the model's centre: inside its domain by construction
  const bool warm_start = std::isfinite(options.start_lon) && std::isfinite(options.start_lat);
  const bool have_inverse =
      !warm_start && model.inverse && evaluate_inverse(model, pixel, h, L, P);
  if (warm_start) {
    L = (options.start_lon - model.lon_offset) / model.lon_scale;
    P = (options.start_lat - model.lat_offset) / model.lat_scale;
  } else if (!have_inverse) {
    L = P = 0.0;
  }

  if (options.use_inverse_coefficients && have_inverse) {
    result.lon = L * model.lon_scale + model.lon_offset;
    result.lat = P * model.lat_scale + model.lat_offset;
    result.residual_px = newton_step(model, L, P, H, target_col, target_row).residual_px;
    result.converged = std::isfinite(result.residual_px);
    return result;
  }

  // Once |r| is below the tolerance one more step is taken: convergence is quadratic there,
  // so it costs one evaluation and takes the residual from ~tolerance·scale (1e-5 px on a
  // 20000-px Pléiades scale) down to ~1e-12 px.
  for (int it = 0;; ++it) {
    const NewtonStep step = newton_step(model, L, P, H, target_col, target_row);
    result.iterations = it;
    result.residual_px = step.residual_px;
    if (!step.finite) break;
    if (step.residual_norm < options.tolerance) {
      result.converged = true;
      if (step.invertible) {
        const NewtonStep polished =
            newton_step(model, L + step.dL, P + step.dP, H, target_col, target_row);
        if (polished.finite && polished.residual_px < step.residual_px) {
          L += step.dL, P += step.dP;
          result.residual_px = polished.residual_px;
        }
      }
      break;
    }
    if (it >= options.max_iterations || !step.invertible) break;
    L += step.dL;
    P += step.dP;
  }
  result.lon = L * model.lon_scale + model.lon_offset;
  result.lat = P * model.lat_scale + model.lat_offset;
  return result;
}

std::vector<Localization> localize(const RpcModel& model, std::span<const Point2> pixels,
                                   std::span<const double> heights,
                                   const LocalizeOptions& options) {
  if (heights.size() != pixels.size() && heights.size() != 1)
    throw_usage_error("localize: ", pixels.size(), " pixels but ", heights.size(),
                      " heights; expected one height per pixel or a single height");
  std::vector<Localization> out(pixels.size());
  const auto count = static_cast<std::ptrdiff_t>(pixels.size());
#pragma omp parallel for schedule(static) if (count > 1024)
  for (std::ptrdiff_t i = 0; i < count; ++i)
    out[i] = localize(model, pixels[i], heights.size() == 1 ? heights[0] : heights[i], options);
  return out;
}

RpcModel cropped(const RpcModel& model, double x0, double y0) {
  RpcModel out = model;
  out.col_offset -= x0;
  out.row_offset -= y0;
  if (out.image_size) out.image_size.reset();  // the crop's size is the caller's to set
  return out;
}

RpcModel scaled(const RpcModel& model, double factor) {
  if (!(factor > 0.0) || !std::isfinite(factor))
    throw_usage_error("RPC scale factor must be a positive number, got ", factor);
  RpcModel out = model;
  out.col_offset = (model.col_offset + 0.5) * factor - 0.5;
  out.row_offset = (model.row_offset + 0.5) * factor - 0.5;
  out.col_scale = model.col_scale * factor;
  out.row_scale = model.row_scale * factor;
  if (model.image_size)
    out.image_size = std::array<int, 2>{static_cast<int>(std::lround((*model.image_size)[0] * factor)),
                                        static_cast<int>(std::lround((*model.image_size)[1] * factor))};
  return out;
}

}  // namespace diastereo::rpc
