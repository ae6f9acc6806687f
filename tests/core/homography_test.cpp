#include "diastereo/core/homography.hpp"

#include <gtest/gtest.h>

#include "diastereo/core/error.hpp"

namespace diastereo {
namespace {

TEST(Homography, TranslationMovesPointsByItsOffset) {
  const Point2 p = Homography::translation(3.5, -2.0).apply({1.0, 1.0});
  EXPECT_DOUBLE_EQ(p.x, 4.5);
  EXPECT_DOUBLE_EQ(p.y, -1.0);
}

TEST(Homography, ProductAppliesRightFactorFirst) {
  const Homography t = Homography::translation(10, 0), s = Homography::scaling(2, 2);
  const Point2 ts = (t * s).apply({1, 1});  // scale, then translate
  const Point2 st = (s * t).apply({1, 1});  // translate, then scale
  EXPECT_DOUBLE_EQ(ts.x, 12.0);
  EXPECT_DOUBLE_EQ(st.x, 22.0);
}

TEST(Homography, RowMajorLayoutActsOnColumnVectors) {
  const Homography h = Homography::from_row_major({1, 2, 3, 4, 5, 6, 0.001, 0.002, 1});
  const Point2 p = h.apply({10, 20});
  const double w = 0.001 * 10 + 0.002 * 20 + 1;
  EXPECT_NEAR(p.x, (10 + 40 + 3) / w, 1e-12);
  EXPECT_NEAR(p.y, (40 + 100 + 6) / w, 1e-12);
  EXPECT_EQ(h.row_major()[2], 3.0);
}

TEST(Homography, InverseUndoesProjectiveMap) {
  const Homography h = Homography::from_row_major({0.9, 0.1, 5, -0.2, 1.1, -7, 1e-4, -2e-4, 1});
  const Homography inv = h.inverse();
  for (const Point2 p : {Point2{0, 0}, Point2{512.5, 300.25}, Point2{-40, 1000}}) {
    const Point2 q = inv.apply(h.apply(p));
    EXPECT_NEAR(q.x, p.x, 1e-9);
    EXPECT_NEAR(q.y, p.y, 1e-9);
  }
  EXPECT_FALSE(h.is_affine());
  EXPECT_TRUE(Homography::translation(1, 2).is_affine());
}

TEST(Homography, SingularMatrixIsRefused) {
  const Homography h = Homography::from_row_major({1, 2, 3, 2, 4, 6, 0, 0, 1});
  EXPECT_THROW(h.inverse(), Error);
}

TEST(Homography, PointAtInfinityIsRefused) {
  const Homography h = Homography::from_row_major({1, 0, 0, 0, 1, 0, 1, 0, 0});
  EXPECT_THROW(h.apply({0, 5}), Error);
}

TEST(Homography, NonFiniteEntriesAreRefused) {
  EXPECT_THROW(Homography::from_row_major({1, 0, NAN, 0, 1, 0, 0, 0, 1}), Error);
}

}  // namespace
}  // namespace diastereo
