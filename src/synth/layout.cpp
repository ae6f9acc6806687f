// Where things are in a synthetic town: the road grid, lots, buildings, trees, ponds, cars.

#include <algorithm>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/io/crs.hpp"
#include "diastereo/synth/noise.hpp"
#include "diastereo/synth/scene.hpp"

namespace diastereo::synth {
namespace {

void check_spec(const SceneSpec& s) {
  if (!(s.size_m > 0) || !std::isfinite(s.size_m))
    throw_usage_error("scene size must be positive, got ", s.size_m);
  if (!(s.gsd_m > 0) || !std::isfinite(s.gsd_m))
    throw_usage_error("scene GSD must be positive, got ", s.gsd_m);
  if (s.size_m / s.gsd_m > 20000)
    throw_usage_error("scene of ", s.size_m / s.gsd_m, " cells per side is too large (max 20000)");
  if (s.size_m / s.gsd_m < 16)
    throw_usage_error("scene must be at least 16 cells wide, got ", s.size_m / s.gsd_m);
  if (!(s.center_lat > -80 && s.center_lat < 84) || !(s.center_lon >= -180 && s.center_lon <= 180))
    throw_usage_error("scene centre lon ", s.center_lon, ", lat ", s.center_lat,
                      " is outside the UTM domain");
  if (!(s.relief_m >= 0)) throw_usage_error("terrain relief must be >= 0, got ", s.relief_m);
  if (!(s.max_height_m >= 3))
    throw_usage_error("max building height must be >= 3 m, got ", s.max_height_m);
  if (!(s.block_m > s.road_width_m + 12))
    throw_usage_error("block size must exceed road width + 12 m");
  if (!(s.road_width_m > 0)) throw_usage_error("road width must be positive");
  for (double v : {s.building_fill, s.car_occupancy})
    if (!(v >= 0 && v <= 1))
      throw_usage_error("fractions (building_fill, car_occupancy) must be in [0, 1], got ", v);
  if (!(s.tree_density >= 0)) throw_usage_error("tree density must be >= 0");
  if (s.tall_buildings < 0) throw_usage_error("tall_buildings must be >= 0");
}

// Road centre lines every block_m with a little jitter, across the whole scene.
std::vector<double> road_lines(double lo, double hi, double spacing, Random& rng) {
  std::vector<double> lines;
  for (double c = lo + spacing * rng.uniform(0.3, 0.7); c < hi;
       c += spacing * rng.uniform(0.85, 1.15))
    lines.push_back(c);
  return lines;
}

struct Lot {
  Rect area;
};

// Splits the interior of each block into 1–3 × 1–3 lots.
std::vector<Lot> make_lots(const std::vector<double>& xs, const std::vector<double>& ys,
                           double lo_e, double hi_e, double lo_n, double hi_n, double half_road,
                           Random& rng) {
  const double outer = 80;  // lots continue this far past the tile, for oblique views
  std::vector<double> ex = {lo_e - outer}, ny = {lo_n - outer};
  ex.insert(ex.end(), xs.begin(), xs.end());
  ex.push_back(hi_e + outer);
  ny.insert(ny.end(), ys.begin(), ys.end());
  ny.push_back(hi_n + outer);
  std::vector<Lot> lots;
  for (std::size_t i = 0; i + 1 < ex.size(); ++i)
    for (std::size_t j = 0; j + 1 < ny.size(); ++j) {
      const double sidewalk = 2.5;
      const Rect block{ex[i] + half_road + sidewalk, ny[j] + half_road + sidewalk,
                       ex[i + 1] - half_road - sidewalk, ny[j + 1] - half_road - sidewalk};
      if (block.width() < 8 || block.depth() < 8) continue;
      const int ni = std::clamp(static_cast<int>(block.width() / 20.0), 1, 3);
      const int nj = std::clamp(static_cast<int>(block.depth() / 20.0), 1, 3);
      for (int a = 0; a < ni; ++a)
        for (int b = 0; b < nj; ++b)
          lots.push_back(
              {{block.e0 + block.width() * a / ni, block.n0 + block.depth() * b / nj,
                block.e0 + block.width() * (a + 1) / ni, block.n0 + block.depth() * (b + 1) / nj}});
      (void)rng;
    }
  return lots;
}

double footprint_min_terrain(const Scene& scene, const std::vector<Rect>& parts) {
  double lowest = 1e300;
  for (const Rect& r : parts)
    for (double fe : {0.0, 0.5, 1.0})
      for (double fn : {0.0, 0.5, 1.0})
        lowest = std::min(lowest, scene.terrain(r.e0 + fe * r.width(), r.n0 + fn * r.depth()));
  return lowest;
}

Building make_building(const Scene& scene, const Rect& lot, bool tall, Random& rng) {
  const double setback = rng.uniform(1.5, 4.0);
  Rect main{lot.e0 + setback, lot.n0 + setback, lot.e1 - setback, lot.n1 - setback};
  // Houses do not fill their lot: shrink towards one corner, leaving a yard for trees.
  if (!tall) {
    main.e1 = main.e0 + main.width() * rng.uniform(0.55, 0.95);
    main.n1 = main.n0 + main.depth() * rng.uniform(0.55, 0.95);
  }
  Building b;
  b.parts.push_back(main);
  if (!tall && rng.chance(0.35) && main.width() > 8 && main.depth() > 8) {  // L-shape wing
    const double wing_e = main.width() * rng.uniform(0.35, 0.55),
                 wing_n = main.depth() * rng.uniform(0.3, 0.5);
    b.parts[0].n0 += wing_n;  // the main part shrinks; the wing takes one lower corner
    b.parts.push_back({main.e0, main.n0, main.e0 + wing_e, main.n0 + wing_n + 0.01});
  }
  b.base_m = footprint_min_terrain(scene, b.parts);
  if (tall) {
    b.height_m = rng.uniform(30.0, scene.spec.max_height_m);
    b.gabled = false;
  } else {
    b.height_m = std::min(scene.spec.max_height_m,
                          rng.chance(0.7) ? rng.uniform(3.0, 9.0) : rng.uniform(8.0, 22.0));
    b.gabled = b.height_m < 10 && rng.chance(0.55);
  }
  b.albedo = rng.uniform(0.18, 0.6);
  return b;
}

void place_trees(Scene& scene, const Lot& lot, const Building* building, Random& rng) {
  const double area = lot.area.width() * lot.area.depth();
  const int attempts = static_cast<int>(std::round(area / 100.0 * scene.spec.tree_density * 2));
  for (int k = 0; k < attempts; ++k) {
    Tree t;
    t.radius = rng.uniform(1.8, 4.5);
    t.e = rng.uniform(lot.area.e0 + t.radius, lot.area.e1 - t.radius);
    t.n = rng.uniform(lot.area.n0 + t.radius, lot.area.n1 - t.radius);
    if (!(lot.area.e1 - lot.area.e0 > 2 * t.radius) || !(lot.area.n1 - lot.area.n0 > 2 * t.radius))
      continue;
    bool clear = true;
    if (building)
      for (const Rect& r : building->parts)
        clear = clear && !(t.e > r.e0 - t.radius * 0.6 && t.e < r.e1 + t.radius * 0.6 &&
                           t.n > r.n0 - t.radius * 0.6 && t.n < r.n1 + t.radius * 0.6);
    for (const Pond& p : scene.ponds) clear = clear && !p.contains(t.e, t.n);
    if (!clear || !rng.chance(0.5)) continue;
    t.height = rng.uniform(2.2, 3.5) * t.radius;
    t.base = scene.terrain(t.e, t.n);
    t.tint = rng.uniform();
    scene.trees.push_back(t);
  }
}

void add_parking_slots(Scene& scene, const Road& road) {
  const double half = scene.spec.road_width_m / 2, offset = half - 1.3;
  const double lo = road.along_e ? road.area.e0 : road.area.n0,
               hi = road.along_e ? road.area.e1 : road.area.n1;
  const double centre =
      road.along_e ? 0.5 * (road.area.n0 + road.area.n1) : 0.5 * (road.area.e0 + road.area.e1);
  for (double s = lo + 4; s < hi - 4; s += 6.5)
    for (double side : {-1.0, 1.0}) {
      Car c;
      c.along_e = road.along_e;
      c.e = road.along_e ? s : centre + side * offset;
      c.n = road.along_e ? centre + side * offset : s;
      scene.parking_slots.push_back(c);
    }
}

}  // namespace

std::array<double, 6> Scene::geotransform() const {
  return {origin_e, spec.gsd_m, 0.0, origin_n, 0.0, -spec.gsd_m};
}

double Scene::terrain(double e, double n) const {
  const double scale = spec.relief_m > 10 ? 220.0 : 140.0;
  const double x = e - origin_e, y = origin_n - n;
  return spec.ground_height_m +
         spec.relief_m * 2.0 * (fractal_noise(spec.seed * 31 + 5, x, y, scale, 3) - 0.5);
}

double Scene::min_height() const {
  return spec.ground_height_m - spec.relief_m - 2.0;
}

double Scene::max_height() const {
  double top = spec.ground_height_m + spec.relief_m + 2.0;
  for (const Building& b : buildings) top = std::max(top, b.base_m + b.height_m * 1.4 + 1.0);
  for (const Tree& t : trees) top = std::max(top, t.base + t.height + 1.0);
  return top;
}

Scene generate_scene(const SceneSpec& spec) {
  check_spec(spec);
  Scene scene;
  scene.spec = spec;
  scene.epsg = spec.epsg > 0 ? spec.epsg : io::utm_epsg_for(spec.center_lon, spec.center_lat);
  io::CrsTransform to_utm("EPSG:4326", "EPSG:" + std::to_string(scene.epsg));
  double ce = spec.center_lon, cn = spec.center_lat;
  if (!to_utm.forward(ce, cn))
    throw_usage_error("scene centre cannot be projected to EPSG:", scene.epsg);
  // Align the grid to multiples of the GSD, as LiDAR DSM tiles are.
  scene.width = scene.height = static_cast<int>(std::lround(spec.size_m / spec.gsd_m));
  scene.origin_e = std::round((ce - spec.size_m / 2) / spec.gsd_m) * spec.gsd_m;
  scene.origin_n = std::round((cn + spec.size_m / 2) / spec.gsd_m) * spec.gsd_m;

  Random rng(spec.seed);
  const double lo_e = scene.origin_e, hi_e = lo_e + spec.size_m;
  const double hi_n = scene.origin_n, lo_n = hi_n - spec.size_m;
  const double margin = 80;  // the town continues past the grid: oblique views see it
  const std::vector<double> xs = road_lines(lo_e - margin, hi_e + margin, spec.block_m, rng);
  const std::vector<double> ys = road_lines(lo_n - margin, hi_n + margin, spec.block_m, rng);
  const double half_road = spec.road_width_m / 2;
  for (double x : xs)
    scene.roads.push_back({{x - half_road, lo_n - margin, x + half_road, hi_n + margin}, false});
  for (double y : ys)
    scene.roads.push_back({{lo_e - margin, y - half_road, hi_e + margin, y + half_road}, true});
  for (const Road& r : scene.roads) add_parking_slots(scene, r);

  std::vector<Lot> lots = make_lots(xs, ys, lo_e, hi_e, lo_n, hi_n, half_road, rng);
  // A pond takes the lot nearest a point off the centre (the towers take the centre), so it
  // lies well inside the tile.
  if (spec.water && !lots.empty()) {
    const double pe = lo_e + 0.7 * spec.size_m, pn = lo_n + 0.3 * spec.size_m;
    const auto pond_lot =
        std::min_element(lots.begin(), lots.end(), [&](const Lot& a, const Lot& b) {
          const auto d = [&](const Lot& l) {
            return std::hypot(0.5 * (l.area.e0 + l.area.e1) - pe,
                              0.5 * (l.area.n0 + l.area.n1) - pn);
          };
          return d(a) < d(b);
        });
    const Lot lot = *pond_lot;
    const double re = lot.area.width() * 0.42, rn = lot.area.depth() * 0.42;
    Pond p{0.5 * (lot.area.e0 + lot.area.e1), 0.5 * (lot.area.n0 + lot.area.n1), re, rn, 0};
    p.level = std::min({scene.terrain(p.e, p.n), scene.terrain(p.e - re, p.n),
                        scene.terrain(p.e + re, p.n), scene.terrain(p.e, p.n - rn),
                        scene.terrain(p.e, p.n + rn)}) -
              0.4;
    scene.ponds.push_back(p);
    lots.erase(pond_lot);
  }
  // Towers go into the lots nearest the centre; the others get houses and small blocks.
  std::vector<std::size_t> order(lots.size());
  for (std::size_t i = 0; i < lots.size(); ++i) order[i] = i;
  const double cx = 0.5 * (lo_e + hi_e), cy = 0.5 * (lo_n + hi_n);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const auto d = [&](const Lot& l) {
      return std::hypot(0.5 * (l.area.e0 + l.area.e1) - cx, 0.5 * (l.area.n0 + l.area.n1) - cy);
    };
    return d(lots[a]) < d(lots[b]);
  });
  int towers = 0;
  for (std::size_t k : order) {
    const Lot& lot = lots[k];
    const bool tall =
        towers < spec.tall_buildings && lot.area.width() > 14 && lot.area.depth() > 14;
    const Building* placed = nullptr;
    if (tall || rng.chance(spec.building_fill)) {
      Building b = make_building(scene, lot.area, tall, rng);
      b.id = static_cast<int>(scene.buildings.size());
      scene.buildings.push_back(b);
      placed = &scene.buildings.back();
      towers += tall;
    }
    place_trees(scene, lot, placed, rng);
  }
  return scene;
}

SceneState scene_state(const Scene& scene, std::uint64_t date_seed, std::vector<int> absent) {
  SceneState state;
  Random rng(hash_combine(scene.spec.seed, 0xCA25, static_cast<std::int64_t>(date_seed)));
  for (const Car& slot : scene.parking_slots) {
    if (!rng.chance(scene.spec.car_occupancy)) {
      rng.next();
      continue;
    }
    Car c = slot;
    c.albedo = rng.chance(0.3) ? rng.uniform(0.6, 0.85) : rng.uniform(0.05, 0.45);
    state.cars.push_back(c);
  }
  for (int id : absent)
    if (id < 0 || id >= static_cast<int>(scene.buildings.size()))
      throw_usage_error("building ", id, " does not exist (scene has ", scene.buildings.size(),
                        ")");
  state.absent_buildings = std::move(absent);
  return state;
}

int changeable_building(const Scene& scene) {
  int best = -1;
  double best_area = 0;
  for (const Building& b : scene.buildings) {
    if (b.height_m > 25) continue;
    double area = 0;
    for (const Rect& r : b.parts) area += r.width() * r.depth();
    if (area > best_area) best = b.id, best_area = area;
  }
  if (best < 0) throw_usage_error("the scene has no building that can change between dates");
  return best;
}

}  // namespace diastereo::synth
