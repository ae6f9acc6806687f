// Matching a synthetic satellite pair whose correspondences are known exactly: every pixel of
// a view has its E, N, h (the xyz raster), and the other view's RPC says where that point is.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "diastereo/io/crs.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/match/matcher.hpp"
#include "diastereo/rpc/read.hpp"
#include "diastereo/synth/synth_scene.hpp"
#include "match/texture.hpp"
#include "support/test_support.hpp"

namespace diastereo::match {
namespace {

namespace fs = std::filesystem;
using fixtures::median;

// A small synchronic scene (128 m, 256 × 256 views, the default 3 × 3 rays per pixel: with
// 2 × 2 the aliased edges of lane marks and cars cost SIFT another 0.02 px), written with its
// xyz rasters.
int write_small_synchronic(const fs::path& dir) {
  synth::DatasetSpec spec = synth::preset_spec("synchronic");
  spec.scene.size_m = 128;
  for (synth::ViewSpec& v : spec.views) v.width = v.height = 256;
  const synth::WriteSpec out{dir, true, false, "plain", "SYN_001", {}};
  return synth::write_dataset(spec, out, {"test", "0", "test", "2000-01-01T00:00:00Z"}, {})["epsg"];
}

// Where the right view sees the 3D point behind a left sub-pixel position: bilinear in the
// left xyz raster, refused across a height jump (a roof edge has no single 3D point).
std::optional<Point2> true_right_position(const Image<double>& xyz, const Point2& p,
                                          const rpc::RpcModel& right,
                                          const io::CrsTransform& to_lonlat) {
  const int x0 = static_cast<int>(std::floor(p.x)), y0 = static_cast<int>(std::floor(p.y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= xyz.width() || y0 + 1 >= xyz.height()) return std::nullopt;
  const double fx = p.x - x0, fy = p.y - y0;
  double v[3] = {0, 0, 0}, h_min = INFINITY, h_max = -INFINITY;
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const double w = (i ? fx : 1 - fx) * (j ? fy : 1 - fy);
      for (int b = 0; b < 3; ++b) {
        const double value = xyz(x0 + i, y0 + j, b);
        if (!std::isfinite(value)) return std::nullopt;
        v[b] += w * value;
      }
      h_min = std::min(h_min, xyz(x0 + i, y0 + j, 2));
      h_max = std::max(h_max, xyz(x0 + i, y0 + j, 2));
    }
  if (h_max - h_min > 0.3) return std::nullopt;
  double lon = v[0], lat = v[1];
  to_lonlat.forward(lon, lat);
  return rpc::project(right, {lon, lat, v[2]});
}

struct Agreement {
  std::vector<double> errors;  // px, for the matches with a unique 3D point
  std::vector<Match> good;     // within 1 px of the truth
};

double share(const Agreement& a) {
  return a.errors.empty() ? 0.0 : double(a.good.size()) / double(a.errors.size());
}

Agreement compare_with_truth(const Matches& matches, const Image<double>& left_xyz,
                             const rpc::RpcModel& right_rpc, const io::CrsTransform& to_lonlat) {
  Agreement a;
  for (const Match& m : matches) {
    const std::optional<Point2> truth = true_right_position(left_xyz, m.left, right_rpc, to_lonlat);
    if (!truth) continue;
    a.errors.push_back(distance(*truth, m.right));
    if (a.errors.back() < 1.0) a.good.push_back(m);
  }
  return a;
}

TEST(SyntheticPair, SiftMatchesAgreeWithTheExactCorrespondencesAndTheRpcFilterKeepsThem) {
  diastereo::test::ScratchDir dir;
  const int epsg = write_small_synchronic(dir.path());
  const MatchImage left = read_match_image(dir / "left.tif", std::nullopt, RpcNeed::Required);
  const MatchImage right = read_match_image(dir / "right.tif", std::nullopt, RpcNeed::Required);
  const Image<double> left_xyz = io::read_raster_as<double>(dir / "left.xyz.tif");
  const io::CrsTransform to_lonlat("EPSG:" + std::to_string(epsg), "EPSG:4326");

  // Ratio test + mutual check only: lane marks, cars and tree crowns give SIFT a scatter of a
  // few tenths of a pixel (measured: median 0.37 px, 85 % within 1 px).
  PairMatchOptions unfiltered;
  unfiltered.ransac.reset();
  const MatchResult all = match_pair(left, right, unfiltered);
  const Agreement raw = compare_with_truth(all.matches, left_xyz, *right.rpc, to_lonlat);
  ASSERT_GT(raw.errors.size(), 100u);
  std::printf(
      "ratio + mutual: %zu matches, %zu on a unique 3D point: median error %.3f px, "
      "%.1f%% within 1 px\n",
      all.matches.size(), raw.errors.size(), median(raw.errors), 100 * share(raw));
  EXPECT_LT(median(raw.errors), 0.45);
  EXPECT_GT(share(raw), 0.75);

  // The RPC band only removes matches far from their epipolar line: every correct one stays.
  PairMatchOptions band_only;
  band_only.rpc_filter = true;
  band_only.ransac.reset();
  const MatchResult in_band = match_pair(left, right, band_only);
  ASSERT_TRUE(in_band.stats.after_rpc_filter);
  EXPECT_LT(in_band.matches.size(), all.matches.size());  // it does remove the gross ones
  std::size_t good_in_band = 0;
  for (const Match& g : raw.good)
    if (std::find_if(in_band.matches.begin(), in_band.matches.end(), [&](const Match& m) {
          return m.left == g.left && m.right == g.right;
        }) != in_band.matches.end())
      ++good_in_band;
  EXPECT_EQ(good_in_band, raw.good.size());

  // The default pipeline (band, then F-RANSAC at 0.5 px) gives what the brief asks of matches:
  // measured median 0.29 px, 96 % within 1 px.
  PairMatchOptions pipeline;
  pipeline.rpc_filter = true;
  const MatchResult kept = match_pair(left, right, pipeline);
  const Agreement after = compare_with_truth(kept.matches, left_xyz, *right.rpc, to_lonlat);
  std::printf("RPC band: %zu of %zu, F-RANSAC: %zu; median error %.3f px, %.1f%% within 1 px\n",
              *in_band.stats.after_rpc_filter, in_band.stats.after_mutual, kept.matches.size(),
              median(after.errors), 100 * share(after));
  EXPECT_GT(after.good.size(), raw.good.size() / 2);
  EXPECT_LT(median(after.errors), 0.32);
  EXPECT_GT(share(after), 0.9);
}

TEST(SyntheticPair, RightWindowFromTheRpcsCoversTheLeftRoi) {
  diastereo::test::ScratchDir dir;
  write_small_synchronic(dir.path());
  const rpc::RpcModel l = rpc::read_rpc_from_raster(dir / "left.tif");
  const rpc::RpcModel r = rpc::read_rpc_from_raster(dir / "right.tif");
  const Window roi{64, 64, 96, 96};
  const Window w = right_window_for(l, r, roi, l.min_altitude(), l.max_altitude(), {256, 256}, 10);
  ASSERT_FALSE(w.empty());
  // Every ROI pixel at every height lands inside the window.
  for (double h : {l.min_altitude(), l.alt_offset, l.max_altitude()})
    for (int y = roi.y; y < roi.y + roi.height; y += 19)
      for (int x = roi.x; x < roi.x + roi.width; x += 19) {
        const rpc::Localization g = rpc::localize(l, {double(x), double(y)}, h);
        const Point2 p = rpc::project(r, {g.lon, g.lat, h});
        if (p.x < 0 || p.y < 0 || p.x > 255 || p.y > 255) continue;  // clipped by the image
        EXPECT_TRUE(p.x >= w.x && p.x <= w.x + w.width - 1 && p.y >= w.y &&
                    p.y <= w.y + w.height - 1)
            << p.x << ", " << p.y << " at " << h;
      }
}

}  // namespace
}  // namespace diastereo::match
