#include "diastereo/synth/render.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>

#include "diastereo/core/error.hpp"
#include "diastereo/synth/noise.hpp"

namespace diastereo::synth {
namespace {

using Rgb = std::array<double, 3>;
constexpr double kDeg = std::numbers::pi / 180.0;

Rgb scale(const Rgb& c, double f) {
  return {c[0] * f, c[1] * f, c[2] * f};
}
Rgb mix(const Rgb& a, const Rgb& b, double t) {
  return {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
}

// Everything the albedo of a surface point depends on.
struct SurfacePoint {
  double e, n, h;
  Eigen::Vector3d normal;
  Material material;
  std::uint16_t object;
};

struct Look {
  const Scene& scene;
  const Radiometry& radiometry;
  std::uint64_t seed;

  double texture(std::uint64_t salt, double e, double n, double size, int octaves = 3) const {
    return fractal_noise(seed * 1000003 + salt, e, n, size, octaves);
  }

  bool on_marking(double e, double n) const {
    for (const Road& road : scene.roads) {
      if (!road.area.contains(e, n)) continue;
      const double across = road.along_e ? n - 0.5 * (road.area.n0 + road.area.n1)
                                         : e - 0.5 * (road.area.e0 + road.area.e1);
      const double along = road.along_e ? e : n;
      const bool dash = std::fmod(std::fmod(along, 9.0) + 9.0, 9.0) < 3.0;
      return std::abs(across) < 0.15 && dash;
    }
    return false;
  }

  Rgb vegetation(double e, double n, double tint) const {
    const double leaf = 0.55 + 0.9 * texture(11, e, n, 1.2, 3);
    switch (radiometry.season) {
      case Season::Summer: return scale({0.05, 0.13, 0.04}, leaf);
      case Season::Autumn: {
        const Rgb orange{0.32, 0.15, 0.04}, yellow{0.34, 0.30, 0.07}, green{0.08, 0.13, 0.05};
        return scale(
            tint < 0.5 ? mix(orange, yellow, tint * 2) : mix(yellow, green, (tint - 0.5) * 1.4),
            leaf);
      }
      case Season::LeafOff: return scale({0.16, 0.13, 0.10}, 0.6 + 0.8 * texture(12, e, n, 0.7, 2));
      case Season::Snow: {
        const double snow = texture(13, e, n, 1.5, 2) > 0.55 ? 1.0 : 0.0;
        return mix(scale({0.15, 0.13, 0.11}, leaf), {0.75, 0.76, 0.8}, 0.6 * snow);
      }
    }
    return {0.1, 0.1, 0.1};
  }

  Rgb ground(const SurfacePoint& p) const {
    const bool autumn = radiometry.season == Season::Autumn,
               dormant = radiometry.season == Season::LeafOff;
    switch (p.material) {
      case Material::Grass: {
        const Rgb base = autumn    ? Rgb{0.16, 0.16, 0.07}
                         : dormant ? Rgb{0.2, 0.18, 0.12}
                                   : Rgb{0.09, 0.17, 0.06};
        return scale(base, 0.6 + 0.8 * texture(21, p.e, p.n, 6.0, 4));
      }
      case Material::Soil:
        return scale({0.32, 0.26, 0.19}, 0.65 + 0.7 * texture(22, p.e, p.n, 4.0, 4));
      case Material::Pavement: {
        const bool joint =
            std::fmod(std::abs(p.e), 1.5) < 0.08 || std::fmod(std::abs(p.n), 1.5) < 0.08;
        return scale({0.38, 0.37, 0.35},
                     (joint ? 0.7 : 1.0) * (0.8 + 0.4 * texture(23, p.e, p.n, 2.0, 3)));
      }
      case Material::Road:
      case Material::Marking:
        if (on_marking(p.e, p.n)) return {0.7, 0.68, 0.55};
        return scale({0.10, 0.10, 0.11}, 0.75 + 0.5 * texture(24, p.e, p.n, 3.0, 4));
      case Material::Water:
        return scale({0.025, 0.045, 0.06}, 0.8 + 0.4 * texture(25, p.e, p.n, 3.0, 2));
      default: return {0.2, 0.2, 0.2};
    }
  }

  Rgb building(const SurfacePoint& p, bool wall) const {
    const Building& b = scene.buildings[p.object - 1];
    const double hue = unit_from_hash(hash_combine(seed, b.id, 7));
    const Rgb tint = mix({1.0, 0.85, 0.75}, {0.8, 0.9, 1.05}, hue);
    if (wall) {
      // Façades: floors every 3.2 m, windows every 2.6 m along the wall.
      const double along = std::abs(p.normal.x()) > std::abs(p.normal.y()) ? p.n : p.e;
      const bool window =
          std::fmod(std::abs(along), 2.6) < 1.4 && std::fmod(std::abs(p.h - b.base_m), 3.2) > 1.2;
      return scale(
          tint, b.albedo * (window ? 0.45 : 0.9) * (0.85 + 0.3 * texture(31, along, p.h, 2.0, 2)));
    }
    const double grain = b.gabled ? (0.8 + 0.4 * texture(32, p.e, p.n, 0.8, 2))
                                  : (0.75 + 0.5 * texture(33, p.e, p.n, 3.0, 4));
    return scale(tint, b.albedo * grain);
  }

  Rgb car(const SurfacePoint& p) const {
    const double v = unit_from_hash(hash_combine(seed, p.object, 9));
    const Rgb paint = mix({0.9, 0.9, 0.9}, {0.7, 0.15, 0.1}, v < 0.2 ? 1.0 : 0.0);
    return scale(paint, 0.1 + 0.8 * unit_from_hash(hash_combine(seed, p.object, 10)));
  }

  Rgb albedo(const SurfacePoint& p) const {
    const bool wall = p.normal.z() < 0.35;
    Rgb c;
    if (p.material == Material::Roof && p.object > 0 && p.object <= scene.buildings.size())
      c = building(p, wall);
    else if (p.material == Material::Tree) {
      const std::size_t index = p.object >= 10001 ? p.object - 10001u : 0;
      c = vegetation(p.e, p.n, index < scene.trees.size() ? scene.trees[index].tint : 0.5);
    } else if (p.material == Material::Car)
      c = car(p);
    else
      c = ground(p);

    const bool open_ground = p.material != Material::Roof && p.material != Material::Tree &&
                             p.material != Material::Car && p.material != Material::Water;
    if (radiometry.wet_ground && open_ground) c = scale(c, 0.65);
    // Snow settles on near-horizontal surfaces and hides their texture; roads are ploughed.
    if (radiometry.season == Season::Snow && p.normal.z() > 0.85 && p.material != Material::Water &&
        p.material != Material::Tree && p.material != Material::Car) {
      const double grain = 0.97 + 0.03 * texture(41, p.e, p.n, 5.0, 2);
      const Rgb snow = p.material == Material::Road ? Rgb{0.45, 0.45, 0.47} : Rgb{0.82, 0.83, 0.86};
      c = scale(snow, grain);
    }
    return c;
  }
};

Eigen::Vector3d sun_vector(const SunPosition& sun) {
  const double el = sun.elevation_deg * kDeg, az = sun.azimuth_deg * kDeg;
  return {std::cos(el) * std::sin(az), std::cos(el) * std::cos(az), std::sin(el)};
}

// Sunlit share on the cell-corner grid, read back bilinearly: soft, anti-aliased edges.
class ShadowMap {
 public:
  ShadowMap(const HeightField& field, const Eigen::Vector3d& to_sun)
      : origin_e_(field.origin_e()),
        origin_n_(field.origin_n()),
        step_(field.gsd()),
        width_(field.width() + 1),
        height_(field.height() + 1),
        lit_(width_, height_) {
#pragma omp parallel for schedule(dynamic, 8)
    for (int r = 0; r < height_; ++r)
      for (int c = 0; c < width_; ++c) {
        const double e = origin_e_ + c * step_, n = origin_n_ - r * step_;
        lit_(c, r) = field.sees_sky({e, n, field.height(e, n)}, to_sun) ? 1.0f : 0.0f;
      }
  }
  double lit(double e, double n) const {
    return bilinear_clamped(lit_, (e - origin_e_) / step_, (origin_n_ - n) / step_);
  }

 private:
  double origin_e_, origin_n_, step_;
  int width_, height_;
  Image<float> lit_;
};

}  // namespace

const NameTable<Season>& season_names() {
  static const NameTable<Season> names("season", {{Season::Summer, "summer"},
                                                  {Season::Autumn, "autumn"},
                                                  {Season::LeafOff, "leaf-off"},
                                                  {Season::Snow, "snow"}});
  return names;
}

Season season_for_month(int month, double latitude) {
  if (latitude < 0) month = (month + 5) % 12 + 1;  // southern hemisphere: six months later
  if (month == 12 || month <= 2) return Season::LeafOff;
  if (month >= 9) return Season::Autumn;
  return Season::Summer;
}

RenderedView render_view(const Scene& scene, const SurfaceRasters& surface,
                         const HeightField& field, const PushbroomCamera& camera,
                         const SunPosition& sun, const Radiometry& rad,
                         const Execution& execution) {
  if (rad.supersampling < 1 || rad.supersampling > 8)
    throw_usage_error("supersampling must be 1 to 8 rays per axis, got ", rad.supersampling);
  if (sun.elevation_deg <= 0 || sun.elevation_deg > 90)
    throw_usage_error("sun elevation ", sun.elevation_deg,
                      "° is impossible for a daylight image (expected 0 to 90°)");
  const int w = camera.spec().width, h = camera.spec().height, bands = rad.rgb ? 3 : 1,
            k = rad.supersampling;
  const Eigen::Vector3d to_sun = sun_vector(sun);
  Progress& progress = execution.progress_sink();
  progress.update(0.0, "shadows");
  const ShadowMap shadows(field, to_sun);
  const Look look{scene, rad, scene.spec.seed};
  RenderedView out{Image<std::uint16_t>(w, h, bands), Image<double>(w, h, 3, NAN),
                   Image<std::uint8_t>(w, h)};
  ProgressCounter rows(progress, static_cast<std::size_t>(h), "rendering");

  const auto shade = [&](const Eigen::Vector3d& hit, Rgb& sum) {
    int c, r;
    field.nearest_cell(hit.x(), hit.y(), c, r);
    SurfacePoint p{hit.x(),
                   hit.y(),
                   hit.z(),
                   field.normal(hit.x(), hit.y()),
                   static_cast<Material>(surface.material(c, r)),
                   surface.object(c, r)};
    // A steep patch between a roof cell and the ground belongs to the building: its façade.
    if (p.normal.z() < 0.35 && p.material != Material::Roof)
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) {
          const int cc = std::clamp(c + dc, 0, surface.material.width() - 1),
                    rr = std::clamp(r + dr, 0, surface.material.height() - 1);
          if (surface.material(cc, rr) == static_cast<std::uint8_t>(Material::Roof))
            p.material = Material::Roof, p.object = surface.object(cc, rr);
        }
    const double direct = std::max(0.0, p.normal.dot(to_sun)) * shadows.lit(p.e, p.n);
    const double sky = rad.ambient * (0.6 + 0.4 * p.normal.z());
    const Rgb a = look.albedo(p);
    for (int b = 0; b < 3; ++b) sum[b] += a[b] * (direct + sky);
  };

#pragma omp parallel for schedule(dynamic, 4)
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      Rgb sum{0, 0, 0};
      int hits = 0;
      std::optional<Eigen::Vector3d> centre;
      for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) {
          const Point2 sub{x + (i + 0.5) / k - 0.5, y + (j + 0.5) / k - 0.5};
          const auto hit = field.intersect(camera.ray(sub));
          if (hit) shade(*hit, sum), ++hits;
          if (2 * i + 1 == k && 2 * j + 1 == k) centre = hit;  // odd k: the pixel centre ray
        }
      if (k % 2 == 0) centre = field.intersect(camera.ray({double(x), double(y)}));
      if (centre) {
        out.xyz(x, y, 0) = centre->x();
        out.xyz(x, y, 1) = centre->y();
        out.xyz(x, y, 2) = centre->z();
        out.lit(x, y) = shadows.lit(centre->x(), centre->y()) > 0.5;
      }
      const double exposure = 0.8 * 2047.0 * rad.gain;
      for (int b = 0; b < bands; ++b) {
        const double radiance =
            hits ? (rad.rgb ? sum[b] : 0.25 * sum[0] + 0.5 * sum[1] + 0.25 * sum[2]) / hits : 0.0;
        const double hazy = radiance * (1 - rad.haze) + rad.haze * 0.35;
        const std::uint64_t hsh = hash_combine(rad.noise_seed, x, y, b);
        const double u1 = std::max(unit_from_hash(hsh), 1e-300), u2 = unit_from_hash(mix64(hsh));
        const double noise =
            rad.noise_dn * std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
        out.image(x, y, b) = static_cast<std::uint16_t>(
            std::clamp(std::lround(exposure * hazy + rad.offset_dn + noise), 0L, 2047L));
      }
    }
    rows.advance();
  }
  return out;
}

}  // namespace diastereo::synth
