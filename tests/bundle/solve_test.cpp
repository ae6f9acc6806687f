// Bundle adjustment on exact synthetic observations: linear cameras whose parallax directions
// differ, shifts known, noise and outliers added.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "diastereo/bundle/bundle.hpp"
#include "support/test_support.hpp"

namespace diastereo::bundle {
namespace {

// An affine camera as an RPC: x = 1000·L + hx·H, y = −1000·P + hy·H in normalised (L, P, H)
// with 0.01° and 100 m scales: about 1 px per metre on the ground, hx/100 px per metre of
// height.
rpc::RpcModel linear_camera(double hx, double hy) {
  rpc::RpcModel m;
  m.lon_offset = 2.35, m.lat_offset = 48.85, m.alt_offset = 50;
  m.lon_scale = 0.01, m.lat_scale = 0.01, m.alt_scale = 100;
  m.col_offset = 1000, m.row_offset = 1000, m.col_scale = 1, m.row_scale = 1;
  m.col_num[1] = 1000, m.col_num[3] = hx;
  m.row_num[2] = -1000, m.row_num[3] = hy;
  m.col_den[0] = m.row_den[0] = 1;
  return m;
}

struct Stack {
  std::vector<rpc::RpcModel> rpcs;
  std::vector<Track> tracks;
};

// Image 0 looks straight down, so that a common height shift moves image 1 along x only: a
// shift of image 1 across x is then fully observable and the solution is the truth itself.
Stack make_stack(const std::vector<Point2>& true_shifts, double noise_px, double outliers) {
  Stack s;
  s.rpcs = {linear_camera(0, 0), linear_camera(50, 0), linear_camera(-20, 40)};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-0.8, 0.8), u01(0, 1);
  std::normal_distribution<double> noise(0, noise_px);
  for (int p = 0; p < 300; ++p) {
    const GeoPoint g{2.35 + 0.01 * unit(rng), 48.85 + 0.01 * unit(rng), 50 + 100 * unit(rng)};
    Track t;
    const int skip = p % 3 == 0 ? -1 : p % 3;  // a third seen by all three, the rest by two
    for (int k = 0; k < 3; ++k) {
      if (k == skip) continue;
      const Point2 q = rpc::project(s.rpcs[k], g);
      t.push_back({k, {q.x + true_shifts[k].x + noise(rng), q.y + true_shifts[k].y + noise(rng)}});
    }
    if (u01(rng) < outliers) t.back().pixel.x += 5;
    s.tracks.push_back(t);
  }
  return s;
}

TEST(SolveShifts, RecoversTheShiftsOfEveryImageButTheReference) {
  const std::vector<Point2> truth = {{0, 0}, {0, -0.4}, {-0.5, 0.5}};
  const Stack s = make_stack(truth, 0.05, 0.05);
  const Solution sol = solve_shifts(s.rpcs, s.tracks, 0, 50);
  ASSERT_EQ(sol.shifts.size(), 3u);
  EXPECT_EQ(sol.shifts[0].dx_px, 0);
  for (int k = 1; k < 3; ++k) {
    EXPECT_NEAR(sol.shifts[k].dx_px, truth[k].x, 0.02) << k;
    EXPECT_NEAR(sol.shifts[k].dy_px, truth[k].y, 0.02) << k;
  }
  EXPECT_LT(sol.inlier_tracks, 300u);  // the outliers are gone
  EXPECT_GT(sol.inlier_tracks, 270u);
  EXPECT_GT(sol.multi_image_tracks, 90u);  // of the 100 seen by all three
  EXPECT_LE(sol.multi_image_tracks, 100u);
  EXPECT_GT(sol.rms_before_px, 0.2);
  EXPECT_LT(sol.rms_after_px, 0.1);
  EXPECT_LT(sol.shifts[2].rms_after_px, 0.1);
}

TEST(SolveShifts, TheCommonHeightShiftKeepsTheFirstPairsHeights) {
  // A shift of image 1 along its parallax is a height change of the pair (0, 1): tie points
  // cannot tell, and the solution keeps that pair as it is (dx of image 1 stays 0), moving the
  // third image consistently: its shift then differs from the truth by the same height change.
  const std::vector<Point2> truth = {{0, 0}, {0.5, 0}, {0, 0}};
  const Stack s = make_stack(truth, 0.02, 0);
  const Solution sol = solve_shifts(s.rpcs, s.tracks, 0, 50);
  EXPECT_NEAR(sol.shifts[1].dx_px, 0, 0.01);
  EXPECT_NEAR(sol.shifts[1].dy_px, 0, 0.01);
  // 0.5 px of image 1 = 1 m of height (0.5 px/m); image 2 moves by 1 m of its own parallax.
  EXPECT_NEAR(sol.shifts[2].dx_px, 0.2, 0.02);
  EXPECT_NEAR(sol.shifts[2].dy_px, -0.4, 0.02);
}

TEST(SolveShifts, TooFewTracksAreRefused) {
  Stack s = make_stack({{0, 0}, {0, 0}, {0, 0}}, 0.05, 0);
  s.tracks.resize(10);
  EXPECT_EQ(test::error_from([&] { solve_shifts(s.rpcs, s.tracks, 0, 50); }).kind(),
            ErrorKind::Input);
  EXPECT_EQ(test::error_from([&] { solve_shifts({s.rpcs[0]}, s.tracks, 0, 50); }).kind(),
            ErrorKind::Usage);
}

TEST(Corrected, AddsTheShiftToTheProjectionAndRecordsIt) {
  const rpc::RpcModel m = linear_camera(30, 0);
  const rpc::RpcModel c = corrected(m, 0.25, -1.5, "a.tif");
  const GeoPoint g{2.351, 48.848, 70};
  const Point2 p = rpc::project(m, g), q = rpc::project(c, g);
  EXPECT_NEAR(q.x - p.x, 0.25, 1e-9);
  EXPECT_NEAR(q.y - p.y, -1.5, 1e-9);
  ASSERT_TRUE(c.correction);
  EXPECT_EQ(c.correction->reference, "a.tif");
  const rpc::RpcModel twice = corrected(c, 0.25, 0, "a.tif");  // corrections add up
  EXPECT_DOUBLE_EQ(twice.correction->dx_px, 0.5);
}

TEST(LinkTracks, ChainsMatchesAcrossPairsAndDropsInconsistentChains) {
  const std::vector<std::vector<Point2>> points = {
      {{0, 0}, {1, 1}, {2, 2}}, {{10, 0}, {11, 1}}, {{20, 0}, {21, 1}, {22, 2}}};
  // 0:0 – 1:0 – 2:0 is one track; 0:1 – 2:1 and 0:1 – 1:1 – 2:2 put two keypoints of image 2
  // into one track (dropped); 0:2 matches nothing.
  const std::vector<Track> tracks =
      link_tracks(points, {{0, 1}, {1, 2}, {0, 2}}, {{{0, 0}, {1, 1}}, {{0, 0}, {1, 2}}, {{1, 1}}});
  ASSERT_EQ(tracks.size(), 1u);
  ASSERT_EQ(tracks[0].size(), 3u);
  EXPECT_EQ(tracks[0][2].image, 2);
  EXPECT_EQ(tracks[0][2].pixel.x, 20);
  EXPECT_EQ(test::error_from([&] {
              link_tracks(points, {{0, 1}}, {{{5, 0}}});
            }).kind(),
            ErrorKind::Usage);
}

}  // namespace
}  // namespace diastereo::bundle
