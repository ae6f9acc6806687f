#pragma once
// Matching a pair of images end to end: features, descriptor matching (ratio, mutual), the RPC
// epipolar band, F-RANSAC; with the counts after every stage. Matches are in full-image
// coordinates (docs/architecture.md §3) and in the canonical order of sort_matches.

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/execution.hpp"
#include "diastereo/mask/mask.hpp"
#include "diastereo/match/descriptor_match.hpp"
#include "diastereo/match/features.hpp"
#include "diastereo/match/filters.hpp"
#include "diastereo/rpc/model.hpp"

namespace diastereo::match {

// An image to match: the whole image, or a window of it, with what the filters need.
struct MatchImage {
  std::string name;                    // for messages, e.g. the file name
  ImageF pixels;                       // the chip
  ChipOrigin origin;                   // full-image position of pixels(0, 0)
  std::array<int, 2> full_size{0, 0};  // [width, height] of the full image
  ImageU8 mask;                        // empty, or the chip's size: nonzero = keypoints allowed
  std::optional<rpc::RpcModel> rpc;    // needed by the RPC filter
};

enum class RpcNeed { None, IfPresent, Required };

// Reads `window` of `path` (all of it when empty) with the bands matching uses (1, or 1-3 of a
// 3-band image) and, as asked, its RPC. Error(Input) for a missing file or a required RPC that
// the image does not have; Error(Usage) for a window outside the image.
// `masks` (placed on this image) make their pixels no data: no keypoint is detected on them.
MatchImage read_match_image(const std::filesystem::path& path,
                            const std::optional<Window>& window = std::nullopt,
                            RpcNeed rpc = RpcNeed::None, const mask::ImageMask& masks = {});

// A whole in-memory image.
MatchImage in_memory_image(ImageF pixels, std::string name = "image");

struct RpcFilterOptions {
  double band_px = 10;  // s2p's epipolar threshold
  int grid = 10;        // virtual matches per axis
  // Heights of the virtual matches; default the left RPC's [alt_off − alt_scale, alt_off +
  // alt_scale].
  std::optional<std::array<double, 2>> altitude_range{};
};

// The learned matcher's settings (features.method = DiskLightGlue).
struct LearnedOptions {
  std::string
      model;  // one combined "disk+lightglue" archive (scripts/export_lightglue.py --combined)
  std::string device = "auto";
  int max_keypoints = -1;  // <0: the model's metadata; 0: all
  float threshold = 0.1f;  // LightGlue's match filter
};

// What the keypoint network gave for one image, in full-image pixels (for inspection and for
// the parity tests against the Python modules: lightglue-match --features).
struct LearnedFeatures {
  std::vector<std::array<double, 2>> keypoints;
  std::vector<float> scores;
  std::vector<float> descriptors;  // keypoints.size() × dim, row-major
  int dim = 0;
};

struct PairMatchOptions {
  FeatureOptions features{};  // features.method picks the matcher, learned ones included
  LearnedOptions learned{};   // with FeatureMethod::DiskLightGlue
  DescriptorMatchOptions matching{};
  bool rpc_filter = false;
  RpcFilterOptions rpc{};
  std::optional<RansacOptions> ransac = RansacOptions{};  // nullopt: no F-RANSAC
};

struct MatchStats {
  std::string method;
  std::size_t keypoints_left = 0, keypoints_right = 0;
  std::size_t after_ratio = 0, after_mutual = 0;
  std::optional<std::size_t> after_rpc_filter;  // empty when the RPC filter was not asked for
  std::size_t after_ransac = 0;
  std::size_t matches = 0;  // what is returned
  bool ransac_applied = false;
  std::string ransac_note;
  std::optional<AffineFundamental> rpc_fundamental;  // the RPC filter's geometry
  std::optional<Window> rpc_region;                  // and the left region it was fitted over
  double seconds_features = 0, seconds_matching = 0, seconds_filtering = 0;  // wall clock
};

// Everything but the timings is deterministic.
nlohmann::json to_json(const MatchStats& stats);

struct MatchResult {
  Matches matches;
  MatchStats stats;
  // The learned method's keypoints of both images (left, right); empty for SIFT and AKAZE.
  std::vector<LearnedFeatures> learned_features;
};

// Stages in this order (for DISK + LightGlue the networks give the keypoints and the candidate
// matches, then the same geometric filters): features of both chips (ROI of options.features
// applies to the left chip only; the caller chooses the right chip), ratio + mutual, RPC epipolar
// band (when rpc_filter; both images need an RPC, else Error(Input)), F-RANSAC. Progress goes to
// execution.progress; OpenCV's own thread count is the caller's (cv::setNumThreads) and does
// not change the result.
MatchResult match_pair(const MatchImage& left, const MatchImage& right,
                       const PairMatchOptions& options, const Execution& execution = {});

// The geometric stages alone, on candidate matches from any matcher (e.g. a learned one): the
// RPC epipolar band when options.rpc_filter, then F-RANSAC when options.ransac. Fills the
// after_rpc_filter / after_ransac / matches / ransac_* / rpc_* fields of `stats`.
Matches apply_geometric_filters(Matches candidates, const MatchImage& left, const MatchImage& right,
                                const PairMatchOptions& options, MatchStats& stats);

// The same on two whole in-memory images without RPCs (e.g. a rectified pair).
MatchResult match_images(const ImageF& left, const ImageF& right, const PairMatchOptions& options,
                         const Execution& execution = {});

}  // namespace diastereo::match
