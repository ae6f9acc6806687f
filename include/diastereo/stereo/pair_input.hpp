#pragma once
// The pair a dense matcher reads (sgm-match, monster-infer; docs/sgm-match.md, "Any rectified
// pair"): rect.json from rpc-rectify, or two images already rectified by anything else (US3D /
// DFC2019 Track 2, another tool, Middlebury-style data). Both give the matchers the same thing:
// two image files of one size, and for rect.json its disparity range. Images given directly
// carry no range and no cameras: the caller gives the range, and the disparity it writes can be
// scored (eval-disparity) but not triangulated.

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "diastereo/core/image.hpp"
#include "diastereo/mask/mask.hpp"

namespace diastereo::stereo {

struct PairSource {
  std::filesystem::path rectification;  // rect.json; or empty, and then the two images:
  std::filesystem::path left, right;
  // No-data value of images that declare none (in their own values); a declared nodata is
  // always honoured.
  std::optional<double> nodata;
  // Masks of the two images as matched (mask/mask.hpp: rasters of their size, or polygons in
  // their pixel coordinates; they have no RPC to place ground masks): their pixels are no data.
  std::vector<mask::MaskFile> left_masks, right_masks;
};

struct ResolvedPair {
  std::filesystem::path left_image, right_image;  // absolute
  int width = 0, height = 0;
  int left_bands = 0, right_bands = 0;
  std::optional<std::array<double, 2>> range;  // rect.json's [d_min, d_max]; none for images
  bool from_rectification = false;
};

// The source the tools' positional arguments name: one path is rect.json, two are LEFT RIGHT.
PairSource pair_source(const std::vector<std::filesystem::path>& paths);

// Checks the source and reads what it says without reading pixels. Errors: Usage (rect.json and
// images both, or neither, or one image), Input (rect.json invalid, an image missing or not a
// raster, the two of different sizes, or of another size than rect.json says).
ResolvedPair resolve_pair(const PairSource& source);

// The integer range [floor(d_min), ceil(d_max)] to search: `requested` when given, else
// rect.json's. Usage error for images without a requested range, or a requested one with min > max.
std::array<int, 2> search_range(const ResolvedPair& pair,
                                const std::optional<std::array<int, 2>>& requested);

// The files the pair reads, to refuse an output written over one of them.
std::vector<std::filesystem::path> pair_files(const PairSource& source, const ResolvedPair& pair);

// The sidecar's `inputs` for the pair: rect.json (when given) and the two images, relative to
// the sidecar's folder.
nlohmann::json pair_inputs_json(const PairSource& source, const ResolvedPair& pair,
                                const std::filesystem::path& sidecar);

// One image of the pair, every band, its nodata (declared, or `source.nodata`) and what `masks`
// (the source's left_masks or right_masks) exclude as NaN.
ImageF read_pair_image(const PairSource& source, const std::filesystem::path& path,
                       const std::vector<mask::MaskFile>& masks = {});

// One band to match on: band `band` (1-based), or with band 0 the mean of all bands (NaN where
// any band is). A one-band image is returned as it is read. Input error for a band out of range.
ImageF matching_band(const ImageF& image, int band, const std::filesystem::path& path);

}  // namespace diastereo::stereo
