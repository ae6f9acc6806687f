#pragma once
// The images of a config with their RPCs and sizes, and the geometry the plan needs from them:
// the ROI carried from the reference image into any image, and whether a tile is seen by the
// other image of its pair.

#include <array>
#include <vector>

#include "diastereo/pipeline/config.hpp"
#include "diastereo/pipeline/plan.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::pipeline {

class SceneImages {
 public:
  // Reads every image's RPC (its file or metadata) and size; Error(Input) naming the image.
  explicit SceneImages(const Config& config);

  const rpc::RpcModel& rpc(int image) const { return rpcs_[image]; }
  std::array<int, 2> size(int image) const { return sizes_[image]; }

  // The config's ROI (reference-image pixels, or the GeoJSON polygon) in image `i`'s pixels:
  // its corners localized with the reference RPC at the middle altitude and projected into
  // image i, bounding box floored and ceiled, clipped to the image. Error(Input) when empty.
  Tile roi_in(int image) const;

  // Whether the right image sees part of the tile over the altitude range (the bounding box of
  // its corners at both ends of the range intersects the right image; s2p's usefulness test).
  bool right_sees(int left, int right, const Tile& tile) const;

  std::array<double, 2> altitude_range(int image) const;

 private:
  Tile reference_roi() const;
  const Config& config_;
  std::vector<rpc::RpcModel> rpcs_;
  std::vector<std::array<int, 2>> sizes_;
};

}  // namespace diastereo::pipeline

namespace diastereo::pipeline {

// run.json's "masks": one row per mask file of every image (its kind, grow, height and the share
// of that image's ROI it excludes) and one per DSM mask; empty when the config has none.
nlohmann::json mask_summary(const Config& config);

// The masks of image i placed on it: ground masks at the middle of its altitude range (or on
// the config's DEM).
mask::ImageMask image_masks(const Config& config, const SceneImages& images, int i);

// Why the unit has nothing to match when its reference image's masks cover its whole tile
// (empty otherwise).
std::string fully_masked_tile(const Plan& plan, const Unit& unit);

}  // namespace diastereo::pipeline
