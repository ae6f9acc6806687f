#include "diastereo/synth/clouds.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "diastereo/synth/noise.hpp"

namespace diastereo::synth {
namespace {

constexpr int kOutlineVertices = 64;
constexpr double kCloudDn = 1850;      // near the 11-bit ceiling, as thick cumulus is
constexpr double kTextureDn = 160;     // the cloud's own texture (what a matcher would latch on)
constexpr double kShadowFactor = 0.4;  // what the ground keeps of its light in the shadow

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

// The blob's opacity at image point p (0 outside the outline, 1 inside its core).
double opacity(const CloudBlob& c, Point2 centre, double x, double y) {
  const double dx = x - centre.x, dy = y - centre.y;
  const double d = std::hypot(dx, dy);
  const double r = c.radius(std::atan2(dy, dx));
  return smoothstep((1 - d / r) / 0.3);
}

}  // namespace

double CloudBlob::radius(double angle) const {
  // Noise along a circle of the angle, so that the outline closes on itself.
  const double wobble = value_noise(seed, 2 + 1.5 * std::cos(angle), 2 + 1.5 * std::sin(angle));
  return radius_px * (0.8 + 0.4 * wobble);
}

std::vector<CloudBlob> place_clouds(int width, int height, int count, std::uint64_t seed,
                                    double sun_azimuth_deg) {
  std::vector<CloudBlob> clouds;
  Random rng(hash_combine(seed, 0xc10d, count));
  const double az = sun_azimuth_deg * std::numbers::pi / 180;
  for (int k = 0; k < count; ++k) {
    CloudBlob c;
    c.radius_px = std::min(width, height) * (0.07 + 0.04 * rng.uniform());
    const double reach = 1.2 * c.radius_px;  // outline at most 1.2 radii from the centre
    const double shadow = 1.6 * c.radius_px;
    c.shadow_offset = {-std::sin(az) * shadow, std::cos(az) * shadow};
    // Both the cloud and its shadow inside the image, a radius from its edges.
    const double x0 = reach + std::max(0.0, -c.shadow_offset.x) + c.radius_px;
    const double x1 = width - 1 - reach - std::max(0.0, c.shadow_offset.x) - c.radius_px;
    const double y0 = reach + std::max(0.0, -c.shadow_offset.y) + c.radius_px;
    const double y1 = height - 1 - reach - std::max(0.0, c.shadow_offset.y) - c.radius_px;
    c.centre = {x0 + (x1 - x0) * rng.uniform(), y0 + (y1 - y0) * rng.uniform()};
    c.seed = hash_combine(seed, 0xb10b, k);
    clouds.push_back(c);
  }
  return clouds;
}

void draw_clouds(Image<std::uint16_t>& image, const std::vector<CloudBlob>& clouds) {
  for (const CloudBlob& c : clouds) {
    const Point2 shadow{c.centre.x + c.shadow_offset.x, c.centre.y + c.shadow_offset.y};
    const int reach = static_cast<int>(std::ceil(1.25 * c.radius_px));
    for (const bool is_shadow : {true, false}) {
      const Point2 at = is_shadow ? shadow : c.centre;
      for (int y = std::max(0, int(at.y) - reach);
           y <= std::min(image.height() - 1, int(at.y) + reach); ++y)
        for (int x = std::max(0, int(at.x) - reach);
             x <= std::min(image.width() - 1, int(at.x) + reach); ++x) {
          const double a = opacity(c, at, x, y);
          if (a <= 0) continue;
          for (int b = 0; b < image.bands(); ++b) {
            const double v = image(x, y, b);
            const double texture = fractal_noise(c.seed + b, x, y, 0.3 * c.radius_px, 4);
            const double out =
                is_shadow ? v * (1 - (1 - kShadowFactor) * a)
                          : (1 - a) * v + a * (kCloudDn + kTextureDn * (texture - 0.5) * 2);
            image(x, y, b) = static_cast<std::uint16_t>(std::clamp(std::lround(out), 0L, 2047L));
          }
        }
    }
  }
}

std::vector<std::vector<Point2>> cloud_outlines(const CloudBlob& c, bool shadow) {
  const Point2 at =
      shadow ? Point2{c.centre.x + c.shadow_offset.x, c.centre.y + c.shadow_offset.y} : c.centre;
  std::vector<Point2> ring;
  for (int k = 0; k < kOutlineVertices; ++k) {
    const double angle = 2 * std::numbers::pi * k / kOutlineVertices;
    // The opacity is 0 from the outline outwards; a polygon through the outline's vertices,
    // pushed out by 2 % for the chords between them, holds every pixel the blob touched.
    const double r = 1.02 * c.radius(angle);
    ring.push_back({at.x + 0.5 + r * std::cos(angle), at.y + 0.5 + r * std::sin(angle)});
  }
  return {ring};
}

nlohmann::json clouds_geojson(const std::vector<CloudBlob>& clouds, const rpc::RpcModel& model,
                              double ground_height_m) {
  nlohmann::json features = nlohmann::json::array();
  for (const CloudBlob& c : clouds)
    for (const bool shadow : {false, true}) {
      nlohmann::json ring = nlohmann::json::array();
      std::vector<Point2> outline = cloud_outlines(c, shadow)[0];
      outline.push_back(outline.front());
      for (const Point2& p : outline) {
        // Corner convention → the RPC's pixel centres.
        const rpc::Localization g = rpc::localize(model, {p.x - 0.5, p.y - 0.5}, ground_height_m);
        ring.push_back({g.lon, g.lat});
      }
      features.push_back(
          {{"type", "Feature"},
           {"properties", {{"kind", shadow ? "shadow" : "cloud"}, {"height_m", ground_height_m}}},
           {"geometry", {{"type", "Polygon"}, {"coordinates", {ring}}}}});
    }
  return {{"type", "FeatureCollection"}, {"features", features}};
}

}  // namespace diastereo::synth
