#pragma once
// rpc-rectify as a library call (the executable and the pipeline driver both use it): reads the
// two images' RPCs, rectifies (rectify.hpp), warps both images and writes left.tif, right.tif
// and rect.json into the output folder, images first and rect.json last.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/rectify/rectify.hpp"
#include "diastereo/rectify/sidecar.hpp"

namespace diastereo::rectify {

struct RectifyJob {
  std::filesystem::path left, right;          // source images
  std::filesystem::path left_rpc, right_rpc;  // empty: the images' own RPC metadata
  std::filesystem::path out_dir;              // receives left.tif, right.tif, rect.json
  std::filesystem::path dem;                  // optional: altitude range from a DEM
  std::string matcher = "sift";               // sift, akaze or disk-lightglue
  std::filesystem::path model;                // learned matcher model (disk-lightglue)
  std::string warp = "float";                 // float or paper
  RectifyOptions options;                     // roi, alt range, margins...
  std::vector<std::string> creation_options;
};

// Runs the job; returns the rectified pair written (rect.json = out_dir / "rect.json").
// Warnings (e.g. the altitude-range fallback) are in pair.rectification.fallback.
RectifiedPair run_rectify(const RectifyJob& job, const io::Provenance& provenance,
                          const Execution& execution = {});

}  // namespace diastereo::rectify
