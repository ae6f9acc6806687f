#pragma once
// A synthetic town with exact ground truth: terrain, a road grid, buildings (rectangles and
// L-shapes, flat and gabled roofs), trees, an optional pond and parked cars, on a north-up grid
// in a real UTM zone. Geometry is analytic; the rasters are samples of it at cell centres.

#include <array>
#include <cstdint>
#include <vector>

#include "diastereo/core/image.hpp"

namespace diastereo::synth {

// LAS classification codes as DFC2019 uses them.
enum class LasClass : std::uint8_t { Ground = 2, HighVegetation = 5, Building = 6, Water = 9 };

// What a surface is made of, for rendering.
enum class Material : std::uint8_t { Soil, Grass, Road, Marking, Pavement, Roof, Tree, Water, Car };

struct SceneSpec {
  double center_lon = -81.6638;  // Jacksonville, as DFC2019's JAX tiles
  double center_lat = 30.3488;
  int epsg = 0;                  // 0: the UTM zone of the centre
  double size_m = 256;           // square scene side
  double gsd_m = 0.5;            // ground-truth grid spacing
  double ground_height_m = -25;  // mean ellipsoidal ground height (JAX: geoid ≈ −28 m)
  double relief_m = 3;           // terrain amplitude; the "hilly" option uses tens of metres
  double block_m = 64;           // road spacing
  double road_width_m = 10;
  double building_fill = 0.75;  // chance that a lot holds a building
  int tall_buildings = 2;       // 30–60 m towers
  double max_height_m = 60;
  double tree_density = 0.5;  // trees per 100 m² of free yard, roughly
  bool water = false;
  double car_occupancy = 0.35;  // share of parking slots used at each date
  std::uint64_t seed = 1;
};

struct Rect {
  double e0 = 0, n0 = 0, e1 = 0, n1 = 0;  // e0 < e1, n0 < n1
  bool contains(double e, double n) const { return e >= e0 && e < e1 && n >= n0 && n < n1; }
  double width() const { return e1 - e0; }
  double depth() const { return n1 - n0; }
};

struct Building {
  int id = 0;
  std::vector<Rect> parts;  // one rectangle, or two sharing a corner (L-shape)
  double base_m = 0;        // ground height under it
  double height_m = 0;      // eaves above base
  bool gabled = false;      // ridge along the longer side of each part, rise 0.35·half-width
  double albedo = 0.3;
};

struct Tree {
  double e = 0, n = 0, radius = 3, height = 8, base = 0;
  double tint = 0.5;  // per-tree variation of colour (autumn hue, etc.)
};

struct Car {
  double e = 0, n = 0;
  bool along_e = true;
  double length = 4.5, width = 1.8, height = 1.5;
  double albedo = 0.5;
};

struct Road {
  Rect area;
  bool along_e = true;  // axis direction
};

struct Pond {
  double e = 0, n = 0, radius_e = 0, radius_n = 0, level = 0;
  bool contains(double pe, double pn) const {
    const double x = (pe - e) / radius_e, y = (pn - n) / radius_n;
    return x * x + y * y < 1.0;
  }
};

struct Scene {
  SceneSpec spec;
  int epsg = 0;
  double origin_e = 0, origin_n = 0;  // top-left corner of the grid
  int width = 0, height = 0;          // cells
  std::vector<Road> roads;
  std::vector<Building> buildings;
  std::vector<Tree> trees;
  std::vector<Car> parking_slots;  // each date parks cars on some of them
  std::vector<Pond> ponds;

  // GDAL geotransform of the grid (north-up, corner convention).
  std::array<double, 6> geotransform() const;
  double cell_e(double col) const { return origin_e + (col + 0.5) * spec.gsd_m; }
  double cell_n(double row) const { return origin_n - (row + 0.5) * spec.gsd_m; }
  // Smooth terrain height at any (E, N).
  double terrain(double e, double n) const;
  double min_height() const;  // lowest and highest surface of any date, for ray bounds
  double max_height() const;
};

// What varies between acquisition dates in the geometry (appearance is the renderer's).
struct SceneState {
  std::vector<Car> cars;
  std::vector<int> absent_buildings;  // ids of buildings that do not exist at this date
};

// Everything sampled at cell centres of a grid aligned with the scene's, possibly extended by a
// margin so that oblique views see the town continue past the ground-truth tile.
struct SurfaceRasters {
  double origin_e = 0, origin_n = 0;  // top-left corner of these rasters
  double gsd_m = 0.5;
  Image<float> dsm;              // ellipsoidal heights
  Image<std::uint8_t> cls;       // LasClass codes
  Image<std::uint8_t> material;  // Material
  Image<std::uint16_t> object;   // building id + 1, tree index + 1 + 10000, else 0
};

// Throws Error(Usage) on an impossible spec (non-positive size, GSD, heights...).
Scene generate_scene(const SceneSpec& spec);
// Cars parked at this date (drawn from `date_seed`), and the buildings absent.
SceneState scene_state(const Scene& scene, std::uint64_t date_seed, std::vector<int> absent = {});
SurfaceRasters rasterize(const Scene& scene, const SceneState& state, int margin_cells = 0);
// The building a "building change" removes: the largest low building (deterministic).
int changeable_building(const Scene& scene);

}  // namespace diastereo::synth
