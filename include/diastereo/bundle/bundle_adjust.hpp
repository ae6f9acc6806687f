#pragma once
// bundle-adjust as a library call (the executable and the pipeline's "bundle_adjust" both use
// it): images with RPCs → one corrected RPC sidecar per image and the report bundle.json
// (docs/bundle-adjust.md).

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "diastereo/bundle/bundle.hpp"
#include "diastereo/core/execution.hpp"
#include "diastereo/io/dem.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/mask/mask.hpp"
#include "diastereo/match/features.hpp"

namespace diastereo::bundle {

inline constexpr const char* kBundleKind = "bundle";

struct BundleImage {
  std::filesystem::path image;
  std::filesystem::path rpc;  // empty: the image's own RPC metadata
  // Its masks (mask/mask.hpp): no tie point on them (a cloud's keypoints would tie the cloud).
  std::vector<mask::MaskFile> masks;
};

struct BundleJob {
  std::vector<BundleImage> images;  // images[0] is the reference: the ROI is in its pixels
  std::optional<Window> roi;        // reference-image pixels (default: the whole image)
  // A reference DEM: the tie points' median height is anchored to it (bundle.hpp, the gauge).
  io::DemSource dem;
  // Heights of the scene (default: the reference RPC's validity range): where the other
  // images' windows are looked for and where the epipolar pre-filter is fitted.
  std::optional<std::array<double, 2>> altitude_range;
  int max_keypoints = 6000;      // per image, the strongest SIFT keypoints in its window
  double ratio = 0.8;            // Lowe's ratio test
  double epipolar_band_px = 10;  // pre-filter around the RPC epipolar lines (s2p's threshold)
  // Refine each track's observations by correlation against its first one (bundle/refine):
  // SIFT positions are a few tenths of a pixel off, which is the size of the shifts sought.
  bool refine = true;
  SolveOptions solve;
  std::filesystem::path output_dir;  // NN_<image stem>.rpc.json per image, and bundle.json
};

struct BundleResult {
  std::vector<std::filesystem::path> rpc_files;  // in image order; the reference's too
  nlohmann::json report;                         // what bundle.json holds
};

// The sidecar name of image `index` in `output_dir`.
std::filesystem::path corrected_rpc_path(const std::filesystem::path& output_dir, int index,
                                         const std::filesystem::path& image);

// What bundle.json records of the job (its "inputs" and "params"): a rerun whose job gives the
// same two can reuse the sidecars instead of solving again.
nlohmann::json job_inputs_json(const BundleJob& job);
nlohmann::json job_params_json(const BundleJob& job);

// The sidecars of an earlier run of the same job in job.output_dir, when complete.
std::optional<BundleResult> reusable_result(const BundleJob& job);

// Errors: Usage (fewer than two images, options), Input (unreadable image or RPC, no overlap,
// too few consistent tie points: nothing is written then).
BundleResult run_bundle_adjust(const BundleJob& job, const io::Provenance& provenance,
                               const Execution& execution = {});

}  // namespace diastereo::bundle
