#pragma once
// s2p's triangulation fixture (one tile of the Pléiades pair as s2p rectified and matched it,
// ../shared/data/s2p_triangulation) in our conventions (docs/design/s2p-behaviour.md §0, §3.3):
// s2p's secondary pixel is H_sec⁻¹(x + d, y) followed by the pointing matrix A, so our disparity
// is −d and our H_right is H_sec·A⁻¹ (then H_right⁻¹(u − d, v) = A·H_sec⁻¹(x + d_s2p, y)).
// For the end-to-end tests that triangulate it (header only: they alone link rectify).

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/rectify/sidecar.hpp"
#include "diastereo/rpc/read.hpp"

namespace diastereo::test {

inline Homography read_matrix(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::array<double, 9> m{};
  for (double& v : m) in >> v;
  EXPECT_TRUE(in) << path;
  return Homography::from_row_major(m);
}

// The fixture of <pair_dir> (s2p_triangulation/pair_1) as <dir>/disp.json over <dir>/rect.json,
// the left image rectified_ref.tif.
inline bool write_fixture(const std::filesystem::path& dir, const std::filesystem::path& pair_dir,
                          const std::filesystem::path& left, const std::filesystem::path& right) {
  const ImageF s2p_disparity = io::read_raster(pair_dir / "rectified_disp.tif");
  const ImageF mask = io::read_raster(pair_dir / "rectified_mask.png");
  ImageF disparity(s2p_disparity.width(), s2p_disparity.height(), 1, NAN);
  for (std::size_t i = 0; i < disparity.size(); ++i)
    if (mask.data()[i] != 0) disparity.data()[i] = -s2p_disparity.data()[i];
  io::write_raster(dir / "disp.tif", disparity);
  rectify::RectifiedPair pair;
  pair.left_source = left;
  pair.right_source = right;
  pair.left_image = pair.right_image = pair_dir / "rectified_ref.tif";
  pair.inputs = {rpc::read_rpc(left), rpc::read_rpc(right), {1024, 1024}, {1031, 1102}, {}, {}};
  rectify::Rectification& r = pair.rectification;
  const Homography pointing = read_matrix(pair_dir.parent_path() / "global_pointing_pair_1.txt");
  r.h_left = read_matrix(pair_dir / "H_ref.txt");
  r.h_right = read_matrix(pair_dir / "H_sec.txt") * pointing.inverse();
  r.width = disparity.width();
  r.height = disparity.height();
  r.roi = {500, 150, 350, 350};
  r.d_min = -30, r.d_max = 41;
  rectify::write_rectification(dir / "rect.json", pair, nlohmann::json::object(),
                               {"test", "0", "test", ""});
  io::write_sidecar(dir / "disp.json",
                    io::make_sidecar("disparity", {"test", "0", "test", ""},
                                     {{"rectification", "rect.json"}}, nlohmann::json::object()));
  return true;
}

}  // namespace diastereo::test
