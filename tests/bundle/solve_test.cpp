// Bundle adjustment on exact synthetic observations: linear cameras whose parallax directions
// differ, shifts known, noise and outliers added; the gauge (no image privileged, a DEM's
// heights) tried with the odd image in every place of the list.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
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

// The ground the tracks lie on: a smooth terrain of ±30 m around 50 m.
double terrain(double lon, double lat) {
  return 50 + 30 * std::sin((lon - 2.35) * 300) * std::cos((lat - 48.85) * 200);
}

// Tracks on the terrain seen by every image (one in three) or by two of them, each
// observation shifted by its image's true shift, with noise and outliers.
Stack make_stack(std::vector<rpc::RpcModel> cameras, const std::vector<Point2>& true_shifts,
                 double noise_px, double outliers, int points = 300) {
  Stack s;
  s.rpcs = std::move(cameras);
  const int n = static_cast<int>(s.rpcs.size());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-0.8, 0.8), u01(0, 1);
  std::normal_distribution<double> noise(0, noise_px);
  for (int p = 0; p < points; ++p) {
    const double lon = 2.35 + 0.01 * unit(rng), lat = 48.85 + 0.01 * unit(rng);
    const GeoPoint g{lon, lat, terrain(lon, lat)};
    Track t;
    const int a = p % n, b = (a + 1 + (p / n) % (n - 1)) % n;  // a pair, or all every third
    for (int k = 0; k < n; ++k) {
      if (p % 3 != 0 && k != a && k != b) continue;
      const Point2 q = rpc::project(s.rpcs[k], g);
      t.push_back({k, {q.x + true_shifts[k].x + noise(rng), q.y + true_shifts[k].y + noise(rng)}});
    }
    if (u01(rng) < outliers) t.back().pixel.x += 5;
    s.tracks.push_back(t);
  }
  return s;
}

std::vector<rpc::RpcModel> three_cameras() {
  return {linear_camera(0, 0), linear_camera(50, 0), linear_camera(-20, 40)};
}
std::vector<rpc::RpcModel> four_cameras() {
  return {linear_camera(0, 0), linear_camera(50, 0), linear_camera(-20, 40),
          linear_camera(30, -30)};
}

// The ground translation δ (m) that best explains shifts − truth = −J_k δ for these linear
// cameras (J_k: 1 px/m east and north scaled as the camera, hx/100 and hy/100 px per metre up),
// and the largest leftover: a correct solution differs from the truth by a translation only.
double distance_from_family(const std::vector<rpc::RpcModel>& rpcs, const Solution& sol,
                            const std::vector<Point2>& truth) {
  Eigen::MatrixXd J(2 * rpcs.size(), 3);
  Eigen::VectorXd d(2 * rpcs.size());
  const GeoPoint c{2.35, 48.85, 50};
  for (std::size_t k = 0; k < rpcs.size(); ++k) {
    rpc::ProjectionJacobian j;
    rpc::project(rpcs[k], c, &j);
    const double m_lon = 111319.49 * std::cos(48.85 * M_PI / 180), m_lat = 111319.49;
    J.row(2 * k) << j.dx_dlon / m_lon, j.dx_dlat / m_lat, j.dx_dh;
    J.row(2 * k + 1) << j.dy_dlon / m_lon, j.dy_dlat / m_lat, j.dy_dh;
    d(2 * k) = truth[k].x - sol.shifts[k].dx_px;
    d(2 * k + 1) = truth[k].y - sol.shifts[k].dy_px;
  }
  const Eigen::Vector3d delta = J.colPivHouseholderQr().solve(d);
  return (J * delta - d).cwiseAbs().maxCoeff();
}

TEST(SolveShifts, RecoversTheShiftsUpToATranslationOfTheGround) {
  const std::vector<Point2> truth = {{0, 0}, {0, -0.4}, {-0.5, 0.5}};
  const Stack s = make_stack(three_cameras(), truth, 0.05, 0.05);
  const Solution sol = solve_shifts(s.rpcs, s.tracks, 50);
  ASSERT_EQ(sol.shifts.size(), 3u);
  EXPECT_LT(distance_from_family(s.rpcs, sol, truth), 0.02);
  EXPECT_LT(sol.inlier_tracks, 300u);  // the outliers are gone
  EXPECT_GT(sol.inlier_tracks, 270u);
  EXPECT_GT(sol.multi_image_tracks, 90u);  // of the 100 seen by all three
  EXPECT_LE(sol.multi_image_tracks, 100u);
  EXPECT_GT(sol.rms_before_px, 0.2);
  EXPECT_LT(sol.rms_after_px, 0.1);
  EXPECT_LT(sol.shifts[2].rms_after_px, 0.1);
  EXPECT_FALSE(sol.dem);
}

// One image of four is off by 0.8 px along x: the gauge of least correction moves that one and
// leaves the three that agree where they are, whichever place the odd one has in the list.
TEST(SolveShifts, TheOddImageMovesWhereverItIsListed) {
  for (int odd = 0; odd < 4; ++odd) {
    std::vector<Point2> truth(4, Point2{0, 0});
    truth[odd] = {0.8, 0.3};
    const Stack s = make_stack(four_cameras(), truth, 0.03, 0, 400);
    const Solution sol = solve_shifts(s.rpcs, s.tracks, 50);
    for (int k = 0; k < 4; ++k) {
      EXPECT_NEAR(sol.shifts[k].dx_px, truth[k].x, 0.05) << "odd " << odd << ", image " << k;
      EXPECT_NEAR(sol.shifts[k].dy_px, truth[k].y, 0.05) << "odd " << odd << ", image " << k;
    }
  }
}

// The images listed in another order (the tracks' observations renumbered to match) give the
// same shift to every image.
TEST(SolveShifts, TheOrderOfTheImagesChangesNothing) {
  const std::vector<Point2> truth = {{0.6, 0}, {0, -0.4}, {-0.5, 0.5}, {0.1, 0.2}};
  const Stack s = make_stack(four_cameras(), truth, 0.03, 0, 400);
  const Solution base = solve_shifts(s.rpcs, s.tracks, 50);
  std::vector<int> order = {0, 1, 2, 3};
  while (std::next_permutation(order.begin(), order.end())) {
    std::vector<rpc::RpcModel> rpcs(4);
    std::vector<int> place(4);
    for (int k = 0; k < 4; ++k) rpcs[k] = s.rpcs[order[k]], place[order[k]] = k;
    std::vector<Track> tracks = s.tracks;
    for (Track& t : tracks) {
      for (Observation& o : t) o.image = place[o.image];
      std::sort(t.begin(), t.end(), [](auto& a, auto& b) { return a.image < b.image; });
    }
    const Solution sol = solve_shifts(rpcs, tracks, 50);
    for (int k = 0; k < 4; ++k) {
      EXPECT_NEAR(sol.shifts[k].dx_px, base.shifts[order[k]].dx_px, 0.005);
      EXPECT_NEAR(sol.shifts[k].dy_px, base.shifts[order[k]].dy_px, 0.005);
    }
  }
}

// Two images, the second off by 0.8 px along its parallax (x): tie points cannot see it (it is
// a height change of the pair), a DEM can. With the DEM (errors of ±2 m over some 30 m), the
// pair's heights come back: the relative shift along x is the truth's, and the report says how
// far off the heights were (0.8 px / 0.5 px per m = 1.6 m of height).
TEST(SolveShifts, ADemAnchorsTheHeightsOfASinglePair) {
  const std::vector<rpc::RpcModel> cameras = {linear_camera(0, 0), linear_camera(50, 0)};
  const std::vector<Point2> truth = {{0, 0}, {0.8, 0}};
  const Stack s = make_stack(cameras, truth, 0.03, 0, 300);
  const GroundHeight dem = [](double lon, double lat) -> std::optional<double> {
    return terrain(lon, lat) + 2 * std::sin(lon * 2.1e4) * std::cos(lat * 1.7e4);
  };
  const Solution sol = solve_shifts(s.rpcs, s.tracks, 50, {}, dem);
  EXPECT_NEAR(sol.shifts[1].dx_px - sol.shifts[0].dx_px, 0.8, 0.05);
  ASSERT_TRUE(sol.dem);
  EXPECT_GT(sol.dem->tracks, 250u);
  EXPECT_NEAR(sol.dem->before_m, 1.6, 0.15);  // image 1 seen 0.8 px to the right: higher ground
  EXPECT_NEAR(sol.dem->after_m, 0, 0.05);
  EXPECT_GT(sol.dem->mad_m, 0.5);  // the DEM's own noise
  // Without the DEM the same pair keeps a height error: the shift is shared, not found.
  const Solution blind = solve_shifts(s.rpcs, s.tracks, 50);
  EXPECT_LT(blind.shifts[1].dx_px - blind.shifts[0].dx_px, 0.4);
}

TEST(SolveShifts, TooFewTracksAreRefused) {
  Stack s = make_stack(three_cameras(), {{0, 0}, {0, 0}, {0, 0}}, 0.05, 0);
  s.tracks.resize(10);
  EXPECT_EQ(test::error_from([&] { solve_shifts(s.rpcs, s.tracks, 50); }).kind(), ErrorKind::Input);
  EXPECT_EQ(test::error_from([&] { solve_shifts({s.rpcs[0]}, s.tracks, 50); }).kind(),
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
