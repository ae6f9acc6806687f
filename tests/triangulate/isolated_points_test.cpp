// The 3D isolated-point filter on hand-made grids: points on a plane survive, a point floating
// above it is removed, and a point at a step edge is kept by the mercy pass.

#include "diastereo/triangulate/isolated_points.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace diastereo::triangulate {
namespace {

// A w×h grid of points 0.5 m apart on the plane z = 10 + 0.1 x.
RectifiedPoints plane(int w, int h) {
  RectifiedPoints p{ImageF(w, h, 1, NAN),
                    ImageF(w, h, 1, 0.f),
                    Image<double>(w, h, 1, NAN),
                    Image<double>(w, h, 1, NAN),
                    {},
                    32617};
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      p.x(u, v) = 0.5 * u;
      p.y(u, v) = -0.5 * v;
      p.height(u, v) = static_cast<float>(10 + 0.1 * p.x(u, v));
    }
  p.counts.points = std::int64_t{w} * h;
  return p;
}

TEST(IsolatedPoints, GsdIsTheNeighbourSpacing) {
  EXPECT_NEAR(grid_gsd(plane(20, 10)), 0.5, 1e-12);
}

TEST(IsolatedPoints, RemovesAFloatingPointAndKeepsThePlane) {
  RectifiedPoints p = plane(30, 30);
  p.height(15, 15) += 20;
  // Radius 2 m = 4 grid steps: a plane point has ~49 neighbours within 2 m.
  const std::int64_t removed = remove_isolated_points(p, {2.0, 20, 0});
  EXPECT_EQ(removed, 1);
  EXPECT_TRUE(std::isnan(p.height(15, 15)));
  EXPECT_TRUE(std::isnan(p.x(15, 15)));
  EXPECT_FLOAT_EQ(p.height(14, 15), 10 + 0.1 * 7);
}

TEST(IsolatedPoints, CornerPointsSurviveThroughTheMercyPass) {
  RectifiedPoints p = plane(30, 30);
  // A corner point has only a quarter of the neighbours of an inner one: with a minimum of 20
  // it fails the count, but its 8-neighbours are kept and closer than the radius.
  const std::int64_t removed = remove_isolated_points(p, {2.0, 20, 0});
  EXPECT_EQ(removed, 0);
}

TEST(IsolatedPoints, IsolatedClusterGoesAsAWhole) {
  RectifiedPoints p = plane(30, 30);
  for (int v = 5; v < 7; ++v)
    for (int u = 5; u < 7; ++u) p.height(u, v) += 30;  // a 2×2 cluster 30 m up
  EXPECT_EQ(remove_isolated_points(p, {2.0, 20, 0}), 4);
}

TEST(IsolatedPoints, OffByDefaultAndRefusesHugeWindows) {
  RectifiedPoints p = plane(10, 10);
  EXPECT_EQ(remove_isolated_points(p, {0, 0, 0}), 0);
  EXPECT_THROW(remove_isolated_points(p, {100.0, 5, 0}), Error);
}

}  // namespace
}  // namespace diastereo::triangulate
