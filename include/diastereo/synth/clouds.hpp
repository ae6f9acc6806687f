#pragma once
// Clouds drawn into one view of a synthetic scene (synth-scene --clouds): each a bright textured
// blob with a soft edge and the shadow it casts on the ground away from the sun, both drawn in
// the image after rendering (the other views, other dates, see clear sky). Their outlines are
// written as a GeoJSON cloud mask, the way a product's cloud mask comes (docs/masks.md).

#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "diastereo/core/geometry.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::synth {

struct CloudBlob {
  Point2 centre;                      // image pixels (pixel-centre convention)
  double radius_px = 0;               // mean radius; the outline wanders ±20 % around it
  Point2 shadow_offset;               // where its shadow lies, from the blob's centre
  std::uint64_t seed = 0;             // the outline's and the texture's
  double radius(double angle) const;  // the outline at `angle` (radians)
};

// `count` clouds inside a width × height image, away from its edges, their shadows cast away
// from a sun at `sun_azimuth_deg` (clockwise from north; the image's north is up). Deterministic.
std::vector<CloudBlob> place_clouds(int width, int height, int count, std::uint64_t seed,
                                    double sun_azimuth_deg);

// Draws the shadows (darkened ground) and then the clouds (near-saturated, textured) into an
// 11-bit image, every band.
void draw_clouds(Image<std::uint16_t>& image, const std::vector<CloudBlob>& clouds);

// The outlines as polygons (64 vertices, in image pixels, GDAL's corner convention) of each cloud
// and, as a second feature, its shadow.
std::vector<std::vector<Point2>> cloud_outlines(const CloudBlob& cloud, bool shadow);

// A GeoJSON FeatureCollection (lon/lat) of every cloud and shadow outline, each vertex localised
// through `model` at `ground_height_m`; properties: "kind" ("cloud" or "shadow"), "height_m".
nlohmann::json clouds_geojson(const std::vector<CloudBlob>& clouds, const rpc::RpcModel& model,
                              double ground_height_m);

}  // namespace diastereo::synth
