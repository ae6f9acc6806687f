// The masks of a run as run.json and report.html show them (docs/masks.md).

#include <nlohmann/json.hpp>

#include "diastereo/pipeline/images.hpp"

namespace diastereo::pipeline {

mask::ImageMask image_masks(const Config& config, const SceneImages& images, int i) {
  const std::vector<mask::MaskFile>& files = config.images[i].masks;
  if (files.empty()) return {};
  mask::Placement placement;
  placement.rpc = images.rpc(i);
  const std::array<double, 2> range = images.altitude_range(i);
  placement.height = 0.5 * (range[0] + range[1]);
  placement.dem = config.dem;
  return mask::ImageMask(files, images.size(i), placement);
}

std::string fully_masked_tile(const Plan& plan, const Unit& unit) {
  const Config& c = plan.config;
  if (c.images[unit.left].masks.empty()) return "";
  const SceneImages images(c);
  const mask::ImageMask m = image_masks(c, images, unit.left);
  const Window tile{unit.tile.x, unit.tile.y, unit.tile.w, unit.tile.h};
  const ImageU8 excluded = m.excluded(tile);
  for (std::uint8_t v : excluded.values())
    if (!v) return "";
  return "the masks of image " + std::to_string(unit.left) + " (" + m.file_names() +
         ") exclude every pixel of this tile: nothing left to match";
}

nlohmann::json mask_summary(const Config& config) {
  nlohmann::json rows = nlohmann::json::array();
  bool any = !config.dsm.raster.masks.empty();
  for (const ImageEntry& e : config.images) any = any || !e.masks.empty();
  if (!any) return rows;
  const SceneImages images(config);
  for (int i = 0; i < static_cast<int>(config.images.size()); ++i) {
    const mask::ImageMask m = image_masks(config, images, i);
    if (m.empty()) continue;
    const Tile roi = images.roi_in(i);
    const nlohmann::json d = mask::describe(m, Window{roi.x, roi.y, roi.w, roi.h});
    for (nlohmann::json f : d["files"]) {
      f["image"] = i;
      f["roi_excluded_share_all_masks"] = d["excluded_share"];
      rows.push_back(std::move(f));
    }
  }
  for (const mask::MaskFile& f : config.dsm.raster.masks) {
    nlohmann::json row = mask::to_json(f);
    row["image"] = nullptr;
    row["kind"] = "dsm";
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace diastereo::pipeline
