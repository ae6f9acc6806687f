#pragma once
// The RPC00B rational polynomial camera (docs/design/rectification.md §1). Image coordinates follow
// docs/architecture.md §3 (integer = pixel centre, 0-based); parsers convert other conventions
// (DIMAP's 1-based offsets) on read, so every RpcModel in memory speaks ours.

#include <array>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "diastereo/core/geometry.hpp"

namespace diastereo::rpc {

// 20 coefficients in the standard RPC00B term order, with L = lon, P = lat, H = height:
// 1, L, P, H, LP, LH, PH, L², P², H², PLH, L³, LP², LH², L²P, P³, PH², L²H, P²H, H³.
using Polynomial = std::array<double, 20>;

// Optional image → ground coefficients (DIMAP "Direct_Model", some vendors' inverse RPCs).
// They take normalised (row, col, alt), row in the role of P and col in the role of L, and
// give normalised (lon, lat) with the model's offsets and scales.
struct InverseCoefficients {
  Polynomial lon_num{}, lon_den{}, lat_num{}, lat_den{};
  friend bool operator==(const InverseCoefficients&, const InverseCoefficients&) = default;
};

// The image-space shift that bundle-adjust added to a model (its row and column offsets already
// include it): kept so that rpc-info and the sidecars can say the model was corrected, and by
// how much against which reference image (docs/bundle-adjust.md).
struct ImageCorrection {
  double dx_px = 0, dy_px = 0;
  std::string reference;  // the image held fixed
  friend bool operator==(const ImageCorrection&, const ImageCorrection&) = default;
};

struct RpcModel {
  double row_offset = 0, col_offset = 0, lat_offset = 0, lon_offset = 0, alt_offset = 0;
  double row_scale = 1, col_scale = 1, lat_scale = 1, lon_scale = 1, alt_scale = 1;
  Polynomial row_num{}, row_den{}, col_num{}, col_den{};
  std::optional<InverseCoefficients> inverse;

  // Descriptive, not used by the maths.
  std::string sensor;  // e.g. "WV02", "PHR1A"; empty when the file does not say
  std::string format;  // the format it was read from, e.g. "DigitalGlobe XML"
  std::optional<std::array<int, 2>> image_size;  // [width, height] when the source knows it
  std::optional<ImageCorrection> correction;     // set by bundle-adjust (bundle/bundle.hpp)
  // Set when the model was read for a crop of the product it describes and shifted to the crop
  // (rpc::image_rpc, the CNES pixel-offset convention): the crop's origin in product pixels.
  std::optional<std::array<double, 2>> crop_offset;

  friend bool operator==(const RpcModel&, const RpcModel&) = default;

  double min_altitude() const { return alt_offset - alt_scale; }
  double max_altitude() const { return alt_offset + alt_scale; }
};

// Throws Error(Input) naming `source` and the first offending field: a zero or non-finite
// scale, non-finite offsets or coefficients, an all-zero denominator.
void validate(const RpcModel& model, const std::string& source);

// The 20 monomials of the standard order at normalised (L, P, H), and their derivatives.
Polynomial monomials(double L, double P, double H);

// ∂(image x, y) / ∂(lon, lat, h), in pixels per degree and pixels per metre.
struct ProjectionJacobian {
  double dx_dlon = 0, dx_dlat = 0, dx_dh = 0;
  double dy_dlon = 0, dy_dlat = 0, dy_dh = 0;
};

// Ground → image. Returns (x, y) = (col, row); NaN where a denominator vanishes.
Point2 project(const RpcModel& model, const GeoPoint& ground,
               ProjectionJacobian* jacobian = nullptr);
std::vector<Point2> project(const RpcModel& model, std::span<const GeoPoint> ground);

struct LocalizeOptions {
  double tolerance = 1e-9;  // on the image residual, in normalised image units
  int max_iterations = 100;
  bool use_inverse_coefficients = false;  // evaluate them instead of iterating, when present
  // Where Newton starts, in degrees (e.g. a neighbouring pixel's solution, or the same pixel at
  // a nearby height): one or two steps instead of five, the same result. NaN: the inverse
  // coefficients' estimate when present, else the model's centre.
  double start_lon = std::numeric_limits<double>::quiet_NaN();
  double start_lat = std::numeric_limits<double>::quiet_NaN();
};

struct Localization {
  double lon = 0, lat = 0;
  bool converged = false;
  int iterations = 0;
  double residual_px = 0;  // |project(lon, lat, h) − (x, y)| in pixels at exit
};

// Image + height → ground, by per-point Newton iterations with the analytic 2×2 Jacobian.
// Never throws for a point that does not converge: its `converged` flag says so.
Localization localize(const RpcModel& model, const Point2& pixel, double h,
                      const LocalizeOptions& options = {});
std::vector<Localization> localize(const RpcModel& model, std::span<const Point2> pixels,
                                   std::span<const double> heights,
                                   const LocalizeOptions& options = {});

// The model of the image cropped at integer-or-not offset (x0, y0): pixel (x, y) of the crop
// is pixel (x + x0, y + y0) of the original (docs/design/rectification.md §1.4).
RpcModel cropped(const RpcModel& model, double x0, double y0);
// The model of the image zoomed by `factor` (> 1 enlarges) under the pixel-centre convention:
// x' = (x + 0.5)·factor − 0.5.
RpcModel scaled(const RpcModel& model, double factor);

}  // namespace diastereo::rpc
