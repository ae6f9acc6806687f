#include "diastereo/io/crs.hpp"

#include <gtest/gtest.h>

#include "diastereo/core/error.hpp"

namespace diastereo::io {
namespace {

TEST(Crs, UtmZoneOfKnownPlaces) {
  EXPECT_EQ(utm_epsg_for(-81.66, 30.35), 32617);  // Jacksonville
  EXPECT_EQ(utm_epsg_for(55.45, -21.0), 32740);   // Réunion (the Pléiades pair)
  EXPECT_EQ(utm_epsg_for(180.0, 10.0), 32601);    // the antimeridian wraps to zone 1
  EXPECT_EQ(utm_epsg_for(-180.0, -10.0), 32701);
  EXPECT_THROW(utm_epsg_for(0, 91), Error);
}

TEST(Crs, LonLatToUtmAndBack) {
  CrsTransform t("EPSG:4326", "EPSG:32617");
  double x = -81.0, y = 0.0;  // central meridian of zone 17 on the equator
  ASSERT_TRUE(t.forward(x, y));
  EXPECT_NEAR(x, 500000.0, 1e-6);
  EXPECT_NEAR(y, 0.0, 1e-6);
  x = -81.66378;
  y = 30.34875;
  ASSERT_TRUE(t.forward(x, y));
  ASSERT_TRUE(t.inverse(x, y));
  EXPECT_NEAR(x, -81.66378, 1e-10);
  EXPECT_NEAR(y, 30.34875, 1e-10);
}

TEST(Crs, UnknownCrsIsAnInputError) {
  try {
    CrsTransform t("EPSG:4326", "EPSG:999999");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Input);
    EXPECT_NE(std::string(e.what()).find("EPSG:999999"), std::string::npos);
  }
}

}  // namespace
}  // namespace diastereo::io
