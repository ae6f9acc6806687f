#include "diastereo/rpc/fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "diastereo/core/error.hpp"
#include "rpc/synthetic_rpc.hpp"

namespace diastereo::rpc {
namespace {

using test::synthetic_rpc;

constexpr double kDeg = std::numbers::pi / 180;

struct Vec3 {
  double x = 0, y = 0, z = 0;
};
Vec3 operator+(Vec3 a, Vec3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
Vec3 operator-(Vec3 a, Vec3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
Vec3 operator*(double s, Vec3 a) {
  return {s * a.x, s * a.y, s * a.z};
}
double dot(Vec3 a, Vec3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}

// WGS84 radii of curvature: east-west (prime vertical) and north-south (meridian).
struct Radii {
  double prime_vertical, meridian;
};
Radii wgs84_radii(double lat_deg) {
  const double a = 6378137.0, f = 1 / 298.257223563, e2 = f * (2 - f);
  const double s = std::sin(lat_deg * kDeg), w = std::sqrt(1 - e2 * s * s);
  return {a / w, a * (1 - e2) / (w * w * w)};
}

// A pushbroom satellite 600 km up, looking 20° off nadir to the right of its track and 5°
// forward, at 0.5 m GSD over a square scene centred on Jacksonville (256 m: a 512 × 512 image). The
// ground is a local east-north-up frame at the scene centre whose up axis follows the Earth's
// curvature drop, so the camera is smooth but not a polynomial of lon/lat/h. Rows come from the
// closed-form time at which the (linearly moving, fixed-attitude) scan plane sweeps the point;
// columns from the tangent of the cross-track angle in the scan plane, as on a straight detector
// line.
class PushbroomCamera {
 public:
  static constexpr double kLon = -81.66, kLat = 30.35, kAltitude = 600e3, kGsd = 0.5;
  static constexpr double kIncidence = 20 * kDeg, kPitch = 5 * kDeg, kHeading = 10 * kDeg;
  explicit PushbroomCamera(double side_m = 256, double h_max = 100)
      : side_m_(side_m), h_max_(h_max) {
    const Vec3 up{0, 0, 1};
    along_ = {std::sin(kHeading), std::cos(kHeading), 0};
    across_ = {std::cos(kHeading), -std::sin(kHeading), 0};  // to the right of the track
    scan_normal_ = std::cos(kPitch) * along_ + std::sin(kPitch) * up;
    down_in_plane_ = std::sin(kPitch) * along_ - std::cos(kPitch) * up;
    start_ = kAltitude * up - kAltitude * std::tan(kIncidence) * across_;
    const Vec3 centre{0, 0, 0};
    boresight_ = cross_track_angle(centre);
    const double slant = std::sqrt(dot(start_, start_));
    focal_px_ = slant / (kGsd * std::cos(kIncidence));
    col0_ = row0_ = 0.5 * side_m / kGsd - 0.5;
    row0_ -= scan_time_lines(centre);
  }

  Point2 operator()(const GeoPoint& g) const {
    const Vec3 p = local(g);
    return {col0_ + focal_px_ * std::tan(cross_track_angle(p) - boresight_),
            row0_ + scan_time_lines(p)};
  }

  GroundVolume volume() const {
    const Radii r = wgs84_radii(kLat);
    const double half_lon = 0.5 * side_m_ / (r.prime_vertical * std::cos(kLat * kDeg) * kDeg);
    const double half_lat = 0.5 * side_m_ / (r.meridian * kDeg);
    return {kLon - half_lon, kLon + half_lon, kLat - half_lat, kLat + half_lat, 0, h_max_};
  }

 private:
  static Vec3 local(const GeoPoint& g) {
    const Radii r = wgs84_radii(g.lat);
    const double e = (g.lon - kLon) * kDeg * r.prime_vertical * std::cos(g.lat * kDeg);
    const double n = (g.lat - kLat) * kDeg * r.meridian;
    return {e, n, g.h - (e * e + n * n) / (2 * r.meridian)};
  }
  // The scan plane through start_ + v·t·along sweeps p when (p − S(t))·normal = 0; one line
  // of time moves it one GSD along the track.
  double scan_time_lines(const Vec3& p) const {
    return dot(p - start_, scan_normal_) / (dot(along_, scan_normal_) * kGsd);
  }
  double cross_track_angle(const Vec3& p) const {
    const double t = scan_time_lines(p) * kGsd;
    const Vec3 ray = p - (start_ + t * along_);
    return std::atan2(dot(ray, across_), dot(ray, down_in_plane_));
  }

  double side_m_, h_max_;
  Vec3 along_, across_, scan_normal_, down_in_plane_, start_;
  double boresight_ = 0, focal_px_ = 0, col0_ = 0, row0_ = 0;
};

GroundVolume own_domain(const RpcModel& m) {
  return {m.lon_offset - m.lon_scale, m.lon_offset + m.lon_scale, m.lat_offset - m.lat_scale,
          m.lat_offset + m.lat_scale, m.alt_offset - m.alt_scale, m.alt_offset + m.alt_scale};
}

// synthetic_rpc() with denominators that vary by ±30 % over the domain.
RpcModel strongly_rational_rpc() {
  RpcModel m = synthetic_rpc();
  m.col_den[1] = 0.2, m.col_den[2] = -0.1;
  m.row_den[1] = -0.15, m.row_den[3] = 0.1;
  return m;
}

void report(const char* what, const FitResiduals& r, const char* unit = "px") {
  std::cout << "[ achieved ] " << what << ": max " << r.max_px << ' ' << unit << ", rms "
            << r.rms_px << ' ' << unit << " over " << r.points << " points\n";
}

// Largest of the values seen, NaN as soon as one is NaN (std::max would drop it).
void keep_worst(double& worst, double value) {
  if (!(value <= worst)) worst = value;
}

TEST(RpcFit, RecoversAnExistingRpcOverItsOwnDomain) {
  const RpcModel truth = synthetic_rpc();
  const FitResult r =
      fit_rpc([&](const GeoPoint& g) { return project(truth, g); }, own_domain(truth));
  report("synthetic RPC, fit grid", r.fit);
  report("synthetic RPC, check grid", r.check);
  EXPECT_EQ(r.fit.points, 20 * 20 * 8);
  EXPECT_EQ(r.check.points, 17 * 17 * 7);
  EXPECT_LT(r.check.max_px, 1e-6);
  EXPECT_LT(r.fit.max_px, 1e-6);

  // Also away from both grids, up to the volume's faces.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    const GeoPoint g{truth.lon_offset + u(rng) * truth.lon_scale,
                     truth.lat_offset + u(rng) * truth.lat_scale,
                     truth.alt_offset + u(rng) * truth.alt_scale};
    EXPECT_LT(distance(project(r.model, g), project(truth, g)), 1e-6);
  }
}

TEST(RpcFit, PushbroomCameraFitsWellBelowAHundredthOfAPixel) {
  const PushbroomCamera camera;
  const FitResult r = fit_rpc(camera, camera.volume());
  report("pushbroom, fit grid", r.fit);
  report("pushbroom, check grid", r.check);
  // The camera must really be what it claims: 256 m is ~512 px along both ground axes, and
  // 100 m of height moves the image by ~100·tan(20°)/0.5 ≈ 73 px.
  const GroundVolume v = camera.volume();
  const double lon = PushbroomCamera::kLon, lat = PushbroomCamera::kLat;
  EXPECT_NEAR(distance(camera({v.lon_min, lat, 0}), camera({v.lon_max, lat, 0})), 512, 5);
  EXPECT_NEAR(distance(camera({lon, v.lat_min, 0}), camera({lon, v.lat_max, 0})), 512, 5);
  EXPECT_NEAR(distance(camera({lon, lat, 0}), camera({lon, lat, 100})), 73, 2);
  EXPECT_NEAR(camera({lon, lat, 0}).x, 255.5, 1e-9);
  EXPECT_NEAR(camera({lon, lat, 0}).y, 255.5, 1e-9);
  EXPECT_LT(r.check.max_px, 0.01);
  EXPECT_LE(r.check.rms_px, r.check.max_px);

  // Random points, none on either grid.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst = 0;
  for (int k = 0; k < 500; ++k) {
    const GeoPoint g{v.lon_min + u(rng) * (v.lon_max - v.lon_min),
                     v.lat_min + u(rng) * (v.lat_max - v.lat_min),
                     v.h_min + u(rng) * (v.h_max - v.h_min)};
    keep_worst(worst, distance(project(r.model, g), camera(g)));
  }
  std::cout << "[ achieved ] pushbroom, 500 random points: max " << worst << " px\n";
  EXPECT_LT(worst, 0.01);
}

TEST(RpcFit, NormalisationPutsTheVolumeAndTheImageInTheUnitCube) {
  const PushbroomCamera camera;
  const GroundVolume v = camera.volume();
  const FitResult r = fit_rpc(camera, v);
  const RpcModel& m = r.model;
  const auto expect_unit = [](double lo, double hi, double offset, double scale, const char* n) {
    EXPECT_NEAR((lo - offset) / scale, -1.0, 1e-12) << n;
    EXPECT_NEAR((hi - offset) / scale, 1.0, 1e-12) << n;
  };
  expect_unit(v.lon_min, v.lon_max, m.lon_offset, m.lon_scale, "lon");
  expect_unit(v.lat_min, v.lat_max, m.lat_offset, m.lat_scale, "lat");
  expect_unit(v.h_min, v.h_max, m.alt_offset, m.alt_scale, "h");
  // Every corner of the volume projects into the normalised image square, and the extreme
  // ones reach its edges (the extent comes from the fit grid, which contains the corners).
  double x_lo = 2, x_hi = -2, y_lo = 2, y_hi = -2;
  for (double lon : {v.lon_min, v.lon_max})
    for (double lat : {v.lat_min, v.lat_max})
      for (double h : {v.h_min, v.h_max}) {
        const Point2 p = camera({lon, lat, h});
        const double x = (p.x - m.col_offset) / m.col_scale, y = (p.y - m.row_offset) / m.row_scale;
        EXPECT_GE(x, -1 - 1e-12);
        EXPECT_LE(x, 1 + 1e-12);
        EXPECT_GE(y, -1 - 1e-12);
        EXPECT_LE(y, 1 + 1e-12);
        x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x);
        y_lo = std::min(y_lo, y), y_hi = std::max(y_hi, y);
      }
  EXPECT_NEAR(x_lo, -1, 1e-12);
  EXPECT_NEAR(x_hi, 1, 1e-12);
  EXPECT_NEAR(y_lo, -1, 1e-12);
  EXPECT_NEAR(y_hi, 1, 1e-12);
  EXPECT_EQ(m.row_den[0], 1.0);
  EXPECT_EQ(m.col_den[0], 1.0);
  EXPECT_FALSE(m.inverse.has_value());
}

// Fits forward and inverse coefficients to `camera`, then compares localization by the
// inverse coefficients with Newton localization of the forward ones at random points.
void expect_inverse_matches_newton(const PushbroomCamera& camera, const std::string& name) {
  const GroundVolume v = camera.volume();
  FitOptions options;
  options.fit_inverse = true;
  const FitResult r = fit_rpc(camera, v, options);
  report((name + ", check grid").c_str(), r.check);
  report((name + " inverse, check grid").c_str(), r.inverse_check_m, "m");
  ASSERT_TRUE(r.model.inverse.has_value());
  EXPECT_LT(r.check.max_px, 0.01);
  EXPECT_EQ(r.inverse_check_m.points, 17 * 17 * 7);
  EXPECT_LT(r.inverse_check_m.max_px, 1e-3);  // false for NaN too
  // Forward coefficients are those of the plain fit: the inverse is an addition.
  const FitResult plain = fit_rpc(camera, v);
  EXPECT_EQ(plain.model.col_num, r.model.col_num);
  EXPECT_EQ(plain.model.row_den, r.model.row_den);

  RpcModel forward_only = r.model;
  forward_only.inverse.reset();
  LocalizeOptions direct;
  direct.use_inverse_coefficients = true;
  const Radii radii = wgs84_radii(PushbroomCamera::kLat);
  const double m_per_deg_lon = radii.prime_vertical * std::cos(PushbroomCamera::kLat * kDeg) * kDeg;
  const double m_per_deg_lat = radii.meridian * kDeg;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst = 0;
  for (int k = 0; k < 300; ++k) {
    const GeoPoint g{v.lon_min + u(rng) * (v.lon_max - v.lon_min),
                     v.lat_min + u(rng) * (v.lat_max - v.lat_min),
                     v.h_min + u(rng) * (v.h_max - v.h_min)};
    const Point2 pixel = project(r.model, g);
    const Localization a = localize(r.model, pixel, g.h, direct);
    const Localization b = localize(forward_only, pixel, g.h);
    ASSERT_TRUE(b.converged);
    keep_worst(worst, std::hypot((a.lon - b.lon) * m_per_deg_lon, (a.lat - b.lat) * m_per_deg_lat));
  }
  std::cout << "[ achieved ] " << name << " inverse vs Newton localize, 300 random points: max "
            << worst << " m\n";
  EXPECT_LT(worst, 1e-3);
}

TEST(RpcFit, InverseCoefficientsAgreeWithNewtonLocalization) {
  expect_inverse_matches_newton(PushbroomCamera(), "pushbroom 256 m");
  // A whole 20 km × 20 km scene with 1 km of relief, where neither direction is exact.
  expect_inverse_matches_newton(PushbroomCamera(20e3, 1000), "pushbroom 20 km");
}

template <class Call>
void expect_error(Call&& call, ErrorKind kind, const std::string& fragment) {
  try {
    call();
    ADD_FAILURE() << "expected an error mentioning \"" << fragment << "\"";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), kind) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(RpcFit, DegenerateInputsAreRefusedWithClearErrors) {
  const PushbroomCamera camera;
  const GroundVolume good = camera.volume();

  GroundVolume flat = good;
  flat.h_max = flat.h_min;
  expect_error([&] { fit_rpc(camera, flat); }, ErrorKind::Usage, "one height");

  GroundVolume inverted = good;
  std::swap(inverted.lon_min, inverted.lon_max);
  expect_error([&] { fit_rpc(camera, inverted); }, ErrorKind::Usage, "lon_min < lon_max");

  GroundVolume empty_lat = good;
  empty_lat.lat_max = empty_lat.lat_min;
  expect_error([&] { fit_rpc(camera, empty_lat); }, ErrorKind::Usage, "lat range");

  GroundVolume not_finite = good;
  not_finite.h_max = std::numeric_limits<double>::infinity();
  expect_error([&] { fit_rpc(camera, not_finite); }, ErrorKind::Usage, "not finite");

  FitOptions coarse;
  coarse.grid_h = 3;
  expect_error([&] { fit_rpc(camera, good, coarse); }, ErrorKind::Usage, "grid_h");
  FitOptions no_solve;
  no_solve.iterations = 0;
  expect_error([&] { fit_rpc(camera, good, no_solve); }, ErrorKind::Usage, "iterations");
  FitOptions negative;
  negative.regularization = -1;
  expect_error([&] { fit_rpc(camera, good, negative); }, ErrorKind::Usage, "regularization");
  expect_error([&] { fit_rpc(CameraFunction{}, good); }, ErrorKind::Usage, "empty");

  // A camera with a hole names the ground point where it failed.
  const double hole_lon = good.lon_max;
  const auto holed = [&](const GeoPoint& g) {
    if (g.lon == hole_lon && g.h == good.h_max)
      return Point2{std::numeric_limits<double>::quiet_NaN(), 0};
    return camera(g);
  };
  expect_error([&] { fit_rpc(holed, good); }, ErrorKind::Input, cat("lon ", hole_lon));
  expect_error([&] { fit_rpc(holed, good); }, ErrorKind::Input, "non-finite");

  const auto one_row = [&](const GeoPoint& g) { return Point2{camera(g).x, 7}; };
  expect_error([&] { fit_rpc(one_row, good); }, ErrorKind::Input, "one row");

  // Several periods of a sine across the image are nothing a cubic ratio can follow: the fit
  // bends its denominator through zero, and that model must not come back as a success.
  const RpcModel truth = strongly_rational_rpc();
  const auto wavy = [&](const GeoPoint& g) {
    const Point2 p = project(truth, g);
    return Point2{p.x + 0.5 * std::sin(p.y / 700), p.y + 0.5 * std::cos(p.x / 900)};
  };
  expect_error([&] { fit_rpc(wavy, own_domain(truth)); }, ErrorKind::Runtime, "pole");
}

TEST(RpcFit, FitsAreBitIdentical) {
  const PushbroomCamera camera;
  FitOptions options;
  options.fit_inverse = true;
  const FitResult a = fit_rpc(camera, camera.volume(), options);
  const FitResult b = fit_rpc(camera, camera.volume(), options);
  EXPECT_EQ(a.model, b.model);
  for (const auto& [pa, pb] : {std::pair{&a.model.row_num, &b.model.row_num},
                               std::pair{&a.model.row_den, &b.model.row_den},
                               std::pair{&a.model.col_num, &b.model.col_num},
                               std::pair{&a.model.col_den, &b.model.col_den},
                               std::pair{&a.model.inverse->lon_num, &b.model.inverse->lon_num},
                               std::pair{&a.model.inverse->lat_den, &b.model.inverse->lat_den}})
    EXPECT_EQ(std::memcmp(pa->data(), pb->data(), sizeof(Polynomial)), 0);
  EXPECT_EQ(a.check.max_px, b.check.max_px);
}

TEST(RpcFit, ReweightingMinimisesTheImageErrorNotTheAlgebraicOne) {
  // A strongly rational camera (denominator varying by ±30 %) plus a small non-rational
  // distortion: the unweighted solve minimises x·D − N, which over-weights the points where D
  // is large; 1/D reweighting must not do worse on the image error.
  const RpcModel truth = strongly_rational_rpc();
  const auto camera = [&](const GeoPoint& g) {
    const Point2 p = project(truth, g);
    return Point2{p.x + 0.5 * std::sin(p.y / 3000), p.y + 0.5 * std::cos(p.x / 4000)};
  };
  FitOptions once;
  once.iterations = 1;
  const FitResult unweighted = fit_rpc(camera, own_domain(truth), once);
  const FitResult weighted = fit_rpc(camera, own_domain(truth));
  report("rational camera, 1 solve, fit grid", unweighted.fit);
  report("rational camera, 5 solves, fit grid", weighted.fit);
  EXPECT_LT(weighted.fit.rms_px, unweighted.fit.rms_px);
  EXPECT_LT(weighted.check.rms_px, 1.0);
}

TEST(RpcFit, AffineCameraGivesAConstantDenominator) {
  // An affine camera leaves 9 directions of (N, D) undetermined — (N + x·Q, D + Q) for any
  // quadratic Q fits as well — so only the rank handling decides the denominator: it must stay
  // 1 rather than pick up arbitrary terms that could vanish somewhere.
  const GroundVolume v{-81.7, -81.6, 30.3, 30.4, -50, 450};
  const auto affine = [](const GeoPoint& g) {
    return Point2{1000 + 9.0e4 * (g.lon + 81.65) - 1.2e4 * (g.lat - 30.35) + 0.7 * g.h,
                  2000 - 1.1e4 * (g.lon + 81.65) - 1.0e5 * (g.lat - 30.35) - 0.2 * g.h};
  };
  const FitResult r = fit_rpc(affine, v);
  report("affine camera, check grid", r.check);
  EXPECT_LT(r.check.max_px, 1e-6);
  for (int k = 1; k < 20; ++k) {
    EXPECT_NEAR(r.model.col_den[k], 0, 1e-9) << "col_den term " << k + 1;
    EXPECT_NEAR(r.model.row_den[k], 0, 1e-9) << "row_den term " << k + 1;
  }
  for (int k = 4; k < 20; ++k) EXPECT_NEAR(r.model.col_num[k], 0, 1e-9) << "col_num term " << k + 1;
}

TEST(RpcFit, RegularizationShrinksTheCoefficients) {
  const RpcModel truth = synthetic_rpc();
  const auto camera = [&](const GeoPoint& g) { return project(truth, g); };
  FitOptions damped;
  damped.regularization = 1e-4;
  const FitResult free = fit_rpc(camera, own_domain(truth));
  const FitResult tight = fit_rpc(camera, own_domain(truth), damped);
  const auto non_constant_norm = [](const RpcModel& m) {
    double s = 0;
    for (const Polynomial* p : {&m.col_num, &m.col_den, &m.row_num, &m.row_den})
      for (std::size_t k = 1; k < p->size(); ++k) s += (*p)[k] * (*p)[k];
    return std::sqrt(s);
  };
  report("synthetic RPC, regularization 0, check grid", free.check);
  report("synthetic RPC, regularization 1e-4, check grid", tight.check);
  EXPECT_LT(non_constant_norm(tight.model), non_constant_norm(free.model));
  // It trades accuracy for it: measurably (3.6 px here), not catastrophically.
  EXPECT_GT(tight.check.max_px, 0.1);
  EXPECT_LT(tight.check.max_px, 20);
}

}  // namespace
}  // namespace diastereo::rpc
