#include "diastereo/pipeline/guard.hpp"

#include <cmath>
#include <cstdio>

#include "diastereo/core/error.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/rectify/sidecar.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// "69.3 %": one decimal, as a person reads it in an error message.
std::string percent(double share) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.1f %%", 100 * share);
  return buffer;
}

}  // namespace

std::string TileCheck::summary() const {
  std::string text;
  for (const std::string& f : failures) text += (text.empty() ? "" : "; ") + f;
  return text;
}

json TileCheck::to_json() const {
  return {{"at_bounds", at_bounds},
          {"outside_pair_range", outside_range},
          {"epipolar_rejected", epipolar_rejected},
          {"residual_mad_px", residual_mad_px},
          {"valid", valid},
          {"failures", failures}};
}

TileCheck check_tile(const fs::path& dir, const Tile& tile, const std::array<double, 2>& range,
                     const TileCheckOptions& o) {
  const rectify::RectifiedPair rect = rectify::read_rectification(dir / "rect" / "rect.json");
  const rectify::Rectification& r = rect.rectification;
  const ImageF disparity = io::read_raster(dir / "disp.tif");
  const ImageF heights = io::read_raster(dir / "height.tif");
  if (disparity.width() != heights.width() || disparity.height() != heights.height())
    throw_input_error((dir / "height.tif").string(), ": not on the grid of disp.tif");
  const json counts = io::read_sidecar(dir / "height.json", "heights").value("counts", json());
  std::size_t points = 0, at_bounds = 0, outside = 0;
  for (std::size_t i = 0; i < heights.size(); ++i) {
    const float h = heights.data()[i];
    if (!std::isfinite(h)) continue;
    ++points;
    const double d = disparity.data()[i];
    at_bounds += std::abs(d - r.d_min) <= 1 || std::abs(d - r.d_max) <= 1;
    outside += h < range[0] || h > range[1];
  }
  TileCheck c;
  const double pixels = double(tile.w) * double(tile.h);
  c.valid = pixels > 0 ? double(points) / pixels : 0;
  c.at_bounds = points ? double(at_bounds) / double(points) : 0;
  c.outside_range = points ? double(outside) / double(points) : 0;
  const double with_disparity = counts.value("with_disparity", 0.0);
  c.epipolar_rejected =
      with_disparity > 0 ? counts.value("epipolar_rejected", 0.0) / with_disparity : 0;
  c.residual_mad_px = r.after.mad;
  if (c.at_bounds > o.max_at_bounds)
    c.failures.push_back(cat(percent(c.at_bounds),
                             " of the points lie on the disparity range's "
                             "bounds [",
                             r.d_min, ", ", r.d_max, "]: the range misses the scene"));
  if (c.outside_range > o.max_outside_range)
    c.failures.push_back(cat(percent(c.outside_range),
                             " of the heights lie outside the pair's "
                             "altitude range [",
                             range[0], ", ", range[1], "] m"));
  if (c.epipolar_rejected > o.max_epipolar_rejected)
    c.failures.push_back(
        cat(percent(c.epipolar_rejected), " of the disparities are off their epipolar curves"));
  if (c.residual_mad_px > o.max_residual_mad_px)
    c.failures.push_back(cat("the matches' vertical residuals spread by ", c.residual_mad_px,
                             " px (MAD) after the correction"));
  if (c.valid < o.min_valid)
    c.failures.push_back(cat("only ", percent(c.valid), " of the tile's pixels got a height"));
  return c;
}

}  // namespace diastereo::pipeline
