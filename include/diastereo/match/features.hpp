#pragma once
// Keypoints and descriptors with OpenCV (SIFT, AKAZE) on images of any dtype, in full-image
// coordinates under docs/architecture.md §3 (integers at pixel centres).

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/core/geometry.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/core/names.hpp"

namespace diastereo::match {

// The keypoint methods: OpenCV's SIFT and AKAZE, and the learned DISK + LightGlue, whose
// keypoints and matches both come from networks (match_pair runs it; detect_features does not).
enum class FeatureMethod { Sift, Akaze, DiskLightGlue };

const NameTable<FeatureMethod>& feature_method_names();  // sift, akaze, disk-lightglue
inline const char* to_string(FeatureMethod method) {
  return feature_method_names().name(method).c_str();
}
// Error(Usage) naming the accepted values for anything else.

struct FeatureOptions {
  FeatureMethod method = FeatureMethod::Sift;
  // Detect only inside this window of the full image (intersected with the chip).
  std::optional<Window> roi{};
  // Keep the strongest N keypoints (by detector response, ties broken by position); 0 = all.
  int max_keypoints = 0;
  // Keypoints closer than this to a NaN pixel are dropped: their descriptors would see the
  // black fill of the stretch, not the scene.
  int nodata_margin_px = 4;
  // Percentiles of the robust 8-bit stretch (io::stretch_to_u8).
  double stretch_low_percent = 0.5, stretch_high_percent = 99.5;
};

// Keypoints and one descriptor row per keypoint (CV_32F for SIFT, CV_8U for AKAZE's binary
// descriptors), strongest first, in a deterministic order. Keypoint coordinates are relative to
// `origin` (float would lose millipixels on 40 000-pixel images); point(i) is the full-image
// position.
struct Features {
  FeatureMethod method = FeatureMethod::Sift;
  Point2 origin;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  std::size_t size() const { return keypoints.size(); }
  Point2 point(std::size_t i) const {
    return {origin.x + keypoints[i].pt.x, origin.y + keypoints[i].pt.y};
  }
};

// The single band that matching sees: band 0, or the luminance 0.299 R + 0.587 G + 0.114 B of
// a 3-band image (OpenCV's RGB2GRAY weights, as the paper's screening). NaN stays NaN.
ImageF matching_band(const ImageF& image);

// Where a chip (an image in memory) lies in its full image: the full-image column and row of
// the chip's top-left pixel. {0, 0} when the chip is the whole image.
struct ChipOrigin {
  int x = 0, y = 0;
};

// `mask` is empty or the chip's size, nonzero = keypoints allowed. The chip is reduced to one
// band (matching_band) and stretched robustly to 8 bit; NaN pixels never host keypoints.
// Error(Usage) for a mask of another size or an ROI that misses the chip.
Features detect_features(const ImageF& chip, const FeatureOptions& options,
                         const ImageU8& mask = {}, ChipOrigin origin = {});

}  // namespace diastereo::match
