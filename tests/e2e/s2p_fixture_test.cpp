// s2p's triangulation fixture (one tile of the Pléiades pair as s2p rectified and matched it)
// through triangulate and rasterize-dsm, compared with the DSM s2p made of the whole pair.
// The fixture's conventions are turned into ours by support/s2p_fixture.hpp.

#include "support/s2p_fixture.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/rectify/sidecar.hpp"
#include "diastereo/rpc/read.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

namespace fs = std::filesystem;

TEST(S2pFixture, TriangulatedTileMatchesS2pDsm) {
  DIASTEREO_REQUIRE_DATA(fixture, "s2p_triangulation/pair_1/rectified_disp.tif");
  DIASTEREO_REQUIRE_DATA(left, "pleiades_pair/img_01.tif");
  DIASTEREO_REQUIRE_DATA(right, "pleiades_pair/img_02.tif");
  DIASTEREO_REQUIRE_DATA(s2p_dsm, "pleiades_pair/s2p_dsm.tif");
  const fs::path pair_dir = fixture.parent_path();
  ScratchDir scratch;

  write_fixture(scratch.path(), pair_dir, left, right);

  // s2p: the tile's own pixels (edges included), no epipolar threshold, mean aggregation.
  CommandResult run = run_tool("triangulate", shell_quoted(scratch / "disp.json") + " -o " +
                                                  shell_quoted(scratch / "height.tif") +
                                                  " --keep-all --left-roi 500 150 350 350 --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  run = run_tool("rasterize-dsm", shell_quoted(scratch / "cloud.json") + " -o " +
                                      shell_quoted(scratch / "dsm.tif") + " --like " +
                                      shell_quoted(s2p_dsm) + " --aggregation mean --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.err;

  const ImageF ours = io::read_raster(scratch / "dsm.tif");
  const ImageF theirs = io::read_raster(s2p_dsm);
  std::vector<double> d;
  for (std::size_t i = 0; i < ours.size(); ++i)
    if (std::isfinite(ours.data()[i]) && std::isfinite(theirs.data()[i]))
      d.push_back(double(ours.data()[i]) - theirs.data()[i]);
  ASSERT_GT(d.size(), 50000u);  // the tile covers ~175 m × 175 m at 0.5 m
  double mean = 0, mae = 0;
  for (double v : d) mean += v, mae += std::abs(v);
  mean /= d.size(), mae /= d.size();
  std::vector<double> a;
  for (double v : d) a.push_back(std::abs(v));
  std::sort(a.begin(), a.end());
  const double p99 = a[std::size_t(0.99 * (a.size() - 1))];
  std::cout << "s2p fixture: " << d.size() << " cells, mean " << mean << " m, MAE " << mae
            << " m, p99 " << p99 << " m\n";
  EXPECT_LT(std::abs(mean), 0.05);
  EXPECT_LT(p99, 1.0);

  // The exact solver gives the same DSM (the lattice interpolates exact epipolar curves).
  run = run_tool("triangulate", shell_quoted(scratch / "disp.json") + " -o " +
                                    shell_quoted(scratch / "exact/height.tif") +
                                    " --keep-all --left-roi 500 150 350 350 --quiet --exact");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const ImageF lattice_h = io::read_raster(scratch / "height.tif");
  const ImageF exact_h = io::read_raster(scratch / "exact/height.tif");
  double worst = 0;
  for (std::size_t i = 0; i < lattice_h.size(); ++i) {
    ASSERT_EQ(std::isfinite(lattice_h.data()[i]), std::isfinite(exact_h.data()[i])) << i;
    if (std::isfinite(lattice_h.data()[i]))
      worst = std::max(worst, double(std::abs(lattice_h.data()[i] - exact_h.data()[i])));
  }
  EXPECT_LT(worst, 1e-3);

  // The epipolar errors of s2p's own matches, with its pointing correction: small.
  const nlohmann::json heights = io::read_sidecar(scratch / "height.json", "heights");
  EXPECT_LT(heights["epipolar_error_px"]["median"].get<double>(), 0.5);
}

}  // namespace
}  // namespace diastereo::test
