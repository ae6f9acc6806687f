#pragma once
// Descriptive facts about an RPC model that users ask for first: the image domain it covers,
// its ground footprint and its ground sampling distance.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "diastereo/core/geometry.hpp"
#include "diastereo/io/dem.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::rpc {

// The image extent in continuous pixel coordinates (pixel centres at integers): from the image
// size when the model knows it ([−0.5, w − 0.5]), else the RPC normalisation domain
// (offset ± scale).
struct ImageDomain {
  double x_min = 0, y_min = 0, x_max = 0, y_max = 0;
  bool from_image_size = false;
};
ImageDomain image_domain(const RpcModel& model);

// The four domain corners (top-left, top-right, bottom-right, bottom-left) localized at
// height h. Throws Error(Input) when a corner does not converge.
std::vector<GeoPoint> footprint(const RpcModel& model, double h);

// The lon/lat box an image region covers: its border localized at the model's altitude
// extremes, so that relief displacement is included (a DEM is read over it). Error(Input) when
// no point of the border localizes.
io::GeoBox ground_box(const RpcModel& model, const Box& region);
// A reference DEM read over that box, widened by 10 % (io/dem.hpp).
io::ReferenceDem dem_under(const io::DemSource& dem, const RpcModel& model, const Box& region);

// Ground distance in metres covered by one pixel step along x and along y at the domain
// centre, at height h (local ellipsoid radii; good to ~0.1 % over a pixel).
struct GroundSampling {
  double along_x_m = 0, along_y_m = 0;
};
GroundSampling ground_sampling_distance(const RpcModel& model, double h);

// Metres between two nearby points on the WGS84 ellipsoid at height h (local flat-earth
// approximation with the meridional and prime-vertical radii; exact to <1e-6 over 1 km).
double local_ground_distance(double lon1, double lat1, double lon2, double lat2, double h);

// The documents rpc-info prints (docs/rpc-info.md):
// - the summary of a model read from `file`: format, sensor, altitude range, image domain and
//   size, GSD at alt_offset (null when localization fails there), the coefficients;
// - the footprint at height h as a GeoJSON Feature (a closed lon/lat ring);
// - a projection of (lon, lat, h) and a localization of (x, y, h), with their inputs.
nlohmann::json summary_json(const RpcModel& model, const std::string& file);
nlohmann::json footprint_geojson(const RpcModel& model, double h);
nlohmann::json projection_json(const RpcModel& model, double lon, double lat, double h);
nlohmann::json localization_json(const RpcModel& model, double x, double y, double h);

}  // namespace diastereo::rpc
