#pragma once
// The ground truth of a DSM evaluation (docs/design/evaluation.md §1, §6.1): the GT DSM with its
// nodata made NaN and counted, its grid (from the GeoTIFF, or DFC2019's <AOI>_DSM.txt and the
// city's EPSG when the TIFF has no georeferencing), and the LAS classes resized to it when needed.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/image.hpp"
#include "diastereo/eval/grid.hpp"

namespace diastereo::eval {

inline constexpr std::uint8_t kClassTrees = 5;  // LAS "high vegetation"
inline constexpr std::uint8_t kClassWater = 9;
inline constexpr std::uint8_t kClassNone = 255;  // CLS pixel without a value

struct GroundTruthOptions {
  std::filesystem::path classes;  // empty: <AOI>_CLS.tif / gt_cls.tif beside the DSM if present
  bool no_classes = false;        // ignore any CLS file
  std::filesystem::path dfc_txt;  // empty: <AOI>_DSM.txt beside the DSM if the TIFF needs it
  std::optional<int> epsg;        // CRS when the file has none (default: from the city prefix)
  std::vector<double> sentinels{-999.0};  // GT values that mean "no data" (DFC2019 uses −999)
};

struct NodataCounts {
  long nan = 0;       // NaN in the file
  long declared = 0;  // equal to the band's declared nodata value
  long sentinel = 0;  // equal to one of GroundTruthOptions::sentinels
  long total() const { return nan + declared + sentinel; }
};

struct GroundTruth {
  ImageF dsm;  // NaN where there is no data
  Grid grid;
  std::string grid_source;  // "geotiff" or the DSM.txt path
  NodataCounts nodata;
  std::optional<Image<std::uint8_t>> classes;  // on the DSM grid
  std::filesystem::path classes_path;
  bool classes_resized = false;       // the CLS had another size: nearest neighbour (as the paper)
  std::array<int, 2> classes_size{};  // the CLS file's own [width, height]
};

GroundTruth read_ground_truth(const std::filesystem::path& dsm, const GroundTruthOptions& options);

// Nearest-neighbour resize as skimage's resize(order=0): output cell (c, r) takes the input at
// ((c + 0.5)·w_in/w_out − 0.5, …) rounded, clamped to the image.
Image<std::uint8_t> resize_nearest(const Image<std::uint8_t>& in, int width, int height);

}  // namespace diastereo::eval
