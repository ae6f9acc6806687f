#pragma once
// Exact correspondences of a synthetic pair (synth-scene --write-xyz), for the tests of the
// stages that use them: each left pixel's visible 3D point projected into the right view with
// that view's *true* RPC, kept where the right view sees the same point (not occluded).

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "diastereo/io/crs.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/match/types.hpp"
#include "diastereo/rpc/model.hpp"
#include "diastereo/rpc/read.hpp"

namespace diastereo::test {

struct Truth {
  match::Matches pairs;  // full-image coordinates
  std::vector<double> heights;
  std::vector<Point2> occluded;  // left pixels whose point the right view does not see
};

// The RPC a view was rendered with: <view>.true_rpc.json when the written one is biased.
inline rpc::RpcModel true_rpc(const std::filesystem::path& dir, const std::string& view) {
  const std::filesystem::path biased = dir / (view + ".true_rpc.json");
  return std::filesystem::exists(biased) ? rpc::read_rpc(biased)
                                         : rpc::read_rpc(dir / (view + ".tif"));
}

inline Truth exact_correspondences(const std::filesystem::path& dir, const std::string& left,
                                   const std::string& right, int epsg, int step = 3) {
  const Image<double> xl = io::read_raster_as<double>(dir / (left + ".xyz.tif"));
  const Image<double> xr = io::read_raster_as<double>(dir / (right + ".xyz.tif"));
  const rpc::RpcModel right_rpc = true_rpc(dir, right);
  const io::CrsTransform to_lonlat("EPSG:" + std::to_string(epsg), "EPSG:4326");
  Truth t;
  for (int y = 0; y < xl.height(); y += step)
    for (int x = 0; x < xl.width(); x += step) {
      double e = xl(x, y, 0), n = xl(x, y, 1);
      const double h = xl(x, y, 2);
      if (!std::isfinite(e)) continue;
      const double e0 = e, n0 = n;
      to_lonlat.forward(e, n);
      const Point2 r = rpc::project(right_rpc, {e, n, h});
      const int c = static_cast<int>(std::lround(r.x)), w = static_cast<int>(std::lround(r.y));
      if (c < 0 || w < 0 || c >= xr.width() || w >= xr.height()) continue;
      if (std::hypot(xr(c, w, 0) - e0, xr(c, w, 1) - n0, xr(c, w, 2) - h) > 0.3) {
        t.occluded.push_back({double(x), double(y)});
        continue;
      }
      t.pairs.push_back({{double(x), double(y)}, r, 1.0});
      t.heights.push_back(h);
    }
  return t;
}

}  // namespace diastereo::test
