// Samples the analytic scene at cell centres: DSM, LAS classes, materials and object ids.

#include <algorithm>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/synth/noise.hpp"
#include "diastereo/synth/scene.hpp"

namespace diastereo::synth {
namespace {

constexpr std::uint16_t kTreeIdBase = 10001, kCarIdBase = 30001;

struct Grids {
  SurfaceRasters& out;
  const Scene& scene;

  // The cell range [c0, c1) × [r0, r1) covering an (E, N) box, clipped to the grid.
  void cells(const Rect& box, int& c0, int& c1, int& r0, int& r1) const {
    const double g = out.gsd_m;
    c0 = std::max(0, static_cast<int>(std::floor((box.e0 - out.origin_e) / g - 0.5)));
    c1 = std::min(out.dsm.width(), static_cast<int>(std::ceil((box.e1 - out.origin_e) / g + 0.5)));
    r0 = std::max(0, static_cast<int>(std::floor((out.origin_n - box.n1) / g - 0.5)));
    r1 = std::min(out.dsm.height(), static_cast<int>(std::ceil((out.origin_n - box.n0) / g + 0.5)));
  }

  double cell_e(int c) const { return out.origin_e + (c + 0.5) * out.gsd_m; }
  double cell_n(int r) const { return out.origin_n - (r + 0.5) * out.gsd_m; }

  void raise(int c, int r, double h, LasClass cls, Material material, std::uint16_t object) {
    if (h <= out.dsm(c, r)) return;
    out.dsm(c, r) = static_cast<float>(h);
    out.cls(c, r) = static_cast<std::uint8_t>(cls);
    out.material(c, r) = static_cast<std::uint8_t>(material);
    out.object(c, r) = object;
  }
};

Material ground_material(const Scene& scene, double e, double n) {
  for (const Road& road : scene.roads)
    if (road.area.contains(e, n)) return Material::Road;
  for (const Road& road : scene.roads) {
    const Rect& a = road.area;
    const Rect walk{a.e0 - 2.5, a.n0 - 2.5, a.e1 + 2.5, a.n1 + 2.5};
    if (walk.contains(e, n)) return Material::Pavement;
  }
  return fractal_noise(scene.spec.seed * 13 + 1, e, n, 25.0, 3) > 0.62 ? Material::Soil
                                                                       : Material::Grass;
}

double gable_height(const Rect& r, double e, double n, double eaves) {
  const bool ridge_along_e = r.width() >= r.depth();
  const double half = 0.5 * (ridge_along_e ? r.depth() : r.width());
  const double off =
      ridge_along_e ? std::abs(n - 0.5 * (r.n0 + r.n1)) : std::abs(e - 0.5 * (r.e0 + r.e1));
  return eaves + 0.35 * half * (1.0 - off / half);
}

void splat_ground(Grids& g) {
  const Scene& s = g.scene;
  for (int r = 0; r < g.out.dsm.height(); ++r)
    for (int c = 0; c < g.out.dsm.width(); ++c) {
      const double e = g.cell_e(c), n = g.cell_n(r);
      double h = s.terrain(e, n);
      LasClass cls = LasClass::Ground;
      Material m = ground_material(s, e, n);
      for (const Pond& p : s.ponds)
        if (p.contains(e, n)) h = p.level, cls = LasClass::Water, m = Material::Water;
      g.out.dsm(c, r) = static_cast<float>(h);
      g.out.cls(c, r) = static_cast<std::uint8_t>(cls);
      g.out.material(c, r) = static_cast<std::uint8_t>(m);
      g.out.object(c, r) = 0;
    }
}

void splat_building(Grids& g, const Building& b) {
  for (const Rect& part : b.parts) {
    int c0, c1, r0, r1;
    g.cells(part, c0, c1, r0, r1);
    for (int r = r0; r < r1; ++r)
      for (int c = c0; c < c1; ++c) {
        const double e = g.cell_e(c), n = g.cell_n(r);
        if (!part.contains(e, n)) continue;
        const double eaves = b.base_m + b.height_m;
        const double h = b.gabled ? gable_height(part, e, n, eaves) : eaves;
        g.raise(c, r, h, LasClass::Building, Material::Roof, static_cast<std::uint16_t>(b.id + 1));
      }
  }
}

void splat_tree(Grids& g, const Tree& t, std::size_t index) {
  int c0, c1, r0, r1;
  g.cells({t.e - t.radius, t.n - t.radius, t.e + t.radius, t.n + t.radius}, c0, c1, r0, r1);
  const double crown_base = 0.35 * t.height;
  for (int r = r0; r < r1; ++r)
    for (int c = c0; c < c1; ++c) {
      const double d = std::hypot(g.cell_e(c) - t.e, g.cell_n(r) - t.n) / t.radius;
      if (d >= 1.0) continue;
      const double h = t.base + crown_base + (t.height - crown_base) * std::sqrt(1.0 - d * d);
      g.raise(
          c, r, h, LasClass::HighVegetation, Material::Tree,
          static_cast<std::uint16_t>(std::min<std::size_t>(kTreeIdBase + index, kCarIdBase - 1)));
    }
}

void splat_car(Grids& g, const Car& car, std::size_t index) {
  const double hl = 0.5 * (car.along_e ? car.length : car.width),
               hw = 0.5 * (car.along_e ? car.width : car.length);
  const Rect box{car.e - hl, car.n - hw, car.e + hl, car.n + hw};
  int c0, c1, r0, r1;
  g.cells(box, c0, c1, r0, r1);
  for (int r = r0; r < r1; ++r)
    for (int c = c0; c < c1; ++c) {
      const double e = g.cell_e(c), n = g.cell_n(r);
      if (!box.contains(e, n)) continue;
      g.raise(c, r, g.scene.terrain(e, n) + car.height, LasClass::Ground, Material::Car,
              static_cast<std::uint16_t>(std::min<std::size_t>(kCarIdBase + index, 65535)));
    }
}

}  // namespace

SurfaceRasters rasterize(const Scene& scene, const SceneState& state, int margin_cells) {
  if (margin_cells < 0 || margin_cells > 20000)
    throw_usage_error("raster margin ", margin_cells, " cells out of range");
  const int w = scene.width + 2 * margin_cells, h = scene.height + 2 * margin_cells;
  SurfaceRasters out{scene.origin_e - margin_cells * scene.spec.gsd_m,
                     scene.origin_n + margin_cells * scene.spec.gsd_m,
                     scene.spec.gsd_m,
                     Image<float>(w, h),
                     Image<std::uint8_t>(w, h),
                     Image<std::uint8_t>(w, h),
                     Image<std::uint16_t>(w, h)};
  Grids g{out, scene};
  splat_ground(g);
  for (const Building& b : scene.buildings)
    if (std::find(state.absent_buildings.begin(), state.absent_buildings.end(), b.id) ==
        state.absent_buildings.end())
      splat_building(g, b);
  for (std::size_t i = 0; i < scene.trees.size(); ++i) splat_tree(g, scene.trees[i], i);
  for (std::size_t i = 0; i < state.cars.size(); ++i) splat_car(g, state.cars[i], i);
  return out;
}

}  // namespace diastereo::synth
