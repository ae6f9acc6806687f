// Agreement of our RPC maths with GDAL's RPC transformer, an independent implementation.

#include <gtest/gtest.h>

#include "rpc/gdal_reference.hpp"
#include "rpc/synthetic_rpc.hpp"

namespace diastereo::rpc {
namespace {

TEST(GdalAgreement, PixelConventionIsHalfPixelShift) {
  const RpcModel m = test::synthetic_rpc();
  const test::GdalRpcTransformer gdal(m, 1e-6);
  const GeoPoint g{m.lon_offset + 0.003, m.lat_offset - 0.002, 75.0};
  const Point2 ours = project(m, g);
  double px = 0, ln = 0;
  ASSERT_TRUE(gdal.project(g.lon, g.lat, g.h, px, ln));
  // A zero shift or a full-pixel shift would both fail by ≥ 0.5 px.
  EXPECT_NEAR(px - ours.x, 0.5, 1e-6);
  EXPECT_NEAR(ln - ours.y, 0.5, 1e-6);
}

}  // namespace
}  // namespace diastereo::rpc
