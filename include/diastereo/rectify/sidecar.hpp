#pragma once
// rect.json, the "rectification" sidecar (docs/architecture.md §4): everything a dense matcher and
// the triangulation need — source images and their RPCs inline, homographies at full
// precision, canvas, flip, disparity and altitude ranges — and the QA figures.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "diastereo/io/sidecar.hpp"
#include "diastereo/rectify/rectify.hpp"
#include "diastereo/rectify/warp.hpp"

namespace diastereo::rectify {

inline constexpr const char* kRectificationKind = "rectification";

struct RectifiedPair {
  std::filesystem::path left_source, right_source;  // absolute (resolved from the sidecar)
  std::filesystem::path left_image, right_image;    // rectified images
  PairInputs inputs;
  Rectification rectification;
  WarpMode warp = WarpMode::Float;
  std::string matcher;
  nlohmann::json match_stats = nlohmann::json::object();  // the matcher's own counts and timings
};

// Writes `sidecar_path` atomically; image paths are stored relative to its folder.
void write_rectification(const std::filesystem::path& sidecar_path, const RectifiedPair& pair,
                         const nlohmann::json& params, const io::Provenance& provenance);

// Reads and checks rect.json; Error(Input) naming the file and the field when anything is off.
RectifiedPair read_rectification(const std::filesystem::path& sidecar_path);

}  // namespace diastereo::rectify
