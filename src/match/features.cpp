#include "diastereo/match/features.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <tuple>

#include "diastereo/core/error.hpp"
#include "diastereo/io/quicklook.hpp"

namespace diastereo::match {
namespace {

// OpenCV's SIFT doubles the image first (resize, INTER_LINEAR: pixel centres stay aligned,
// x2 = 2·x + 0.5) but maps keypoints back with x = x2 / 2, as if pixel corners were aligned.
// Every SIFT keypoint is therefore 0.25 px right of and below its true position (measured:
// 0.2500 on every octave, by matching an image with its exact 180° rotation). AKAZE keeps
// centres aligned and needs no correction.
constexpr float kSiftUpsamplingBias = 0.25f;

Window chip_region(const ImageF& chip, const FeatureOptions& options, ChipOrigin origin) {
  Window region{0, 0, chip.width(), chip.height()};
  if (!options.roi) return region;
  const Window& roi = *options.roi;
  const int x0 = std::max(0, roi.x - origin.x), y0 = std::max(0, roi.y - origin.y);
  const int x1 = std::min(chip.width(), roi.x + roi.width - origin.x);
  const int y1 = std::min(chip.height(), roi.y + roi.height - origin.y);
  if (roi.empty() || x1 <= x0 || y1 <= y0)
    throw_usage_error("feature ROI (x ", roi.x, ", y ", roi.y, ", ", roi.width, " x ", roi.height,
                      ") does not overlap the image window (x ", origin.x, ", y ", origin.y, ", ",
                      chip.width(), " x ", chip.height(), ")");
  return {x0, y0, x1 - x0, y1 - y0};
}

template <class T>
Image<T> crop(const Image<T>& image, const Window& w) {
  if (w == Window{0, 0, image.width(), image.height()}) return image;
  Image<T> out(w.width, w.height, image.bands());
  for (int b = 0; b < image.bands(); ++b)
    for (int y = 0; y < w.height; ++y)
      std::copy_n(image.band_data(b) + static_cast<std::size_t>(w.y + y) * image.width() + w.x,
                  w.width, out.band_data(b) + static_cast<std::size_t>(y) * w.width);
  return out;
}

// 255 where a keypoint may sit: the caller's mask, minus a margin around NaN pixels.
cv::Mat detection_mask(const ImageF& band, const ImageU8& mask, int nodata_margin_px) {
  cv::Mat finite(band.height(), band.width(), CV_8U);
  for (int y = 0; y < band.height(); ++y)
    for (int x = 0; x < band.width(); ++x)
      finite.at<std::uint8_t>(y, x) = std::isfinite(band(x, y)) ? 255 : 0;
  if (nodata_margin_px > 0 && cv::countNonZero(finite) < finite.rows * finite.cols) {
    const int k = 2 * nodata_margin_px + 1;
    cv::erode(finite, finite, cv::getStructuringElement(cv::MORPH_RECT, {k, k}));
  }
  if (!mask.empty())
    for (int y = 0; y < band.height(); ++y)
      for (int x = 0; x < band.width(); ++x)
        if (mask(x, y) == 0) finite.at<std::uint8_t>(y, x) = 0;
  return finite;
}

// OpenCV's defaults, as the paper's screening script. With a keypoint budget SIFT describes only
// the strongest 2 × budget it finds (OpenCV keeps every keypoint tied with the last, then drops
// the masked ones): describing all of them is most of its time on a large window, and the
// deterministic choice of the strongest `max_keypoints` below still sees every candidate it
// could keep.
cv::Ptr<cv::Feature2D> make_detector(FeatureMethod method, int max_keypoints) {
  if (method == FeatureMethod::Akaze) return cv::AKAZE::create();
  return cv::SIFT::create(max_keypoints > 0 ? 2 * max_keypoints : 0);
}

// Strongest first; equal responses by position, scale, angle and octave, so the order never
// depends on how OpenCV's threads happened to collect the keypoints.
bool stronger(const cv::KeyPoint& a, const cv::KeyPoint& b) {
  return std::make_tuple(-a.response, a.pt.y, a.pt.x, a.size, a.angle, a.octave, a.class_id) <
         std::make_tuple(-b.response, b.pt.y, b.pt.x, b.size, b.angle, b.octave, b.class_id);
}

Features in_deterministic_order(Features raw, int max_keypoints) {
  std::vector<std::size_t> order(raw.keypoints.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return stronger(raw.keypoints[a], raw.keypoints[b]);
  });
  if (max_keypoints > 0 && order.size() > static_cast<std::size_t>(max_keypoints))
    order.resize(static_cast<std::size_t>(max_keypoints));
  Features out;
  out.method = raw.method;
  out.origin = raw.origin;
  out.keypoints.reserve(order.size());
  out.descriptors.create(static_cast<int>(order.size()), raw.descriptors.cols,
                         raw.descriptors.type());
  for (std::size_t i = 0; i < order.size(); ++i) {
    out.keypoints.push_back(raw.keypoints[order[i]]);
    raw.descriptors.row(static_cast<int>(order[i]))
        .copyTo(out.descriptors.row(static_cast<int>(i)));
  }
  return out;
}

}  // namespace

const NameTable<FeatureMethod>& feature_method_names() {
  static const NameTable<FeatureMethod> names("matcher",
                                              {{FeatureMethod::Sift, "sift"},
                                               {FeatureMethod::Akaze, "akaze"},
                                               {FeatureMethod::DiskLightGlue, "disk-lightglue"}});
  return names;
}

ImageF matching_band(const ImageF& image) {
  ImageF out(image.width(), image.height());
  if (image.bands() != 3) {
    std::copy_n(image.band_data(0), image.band_size(), out.data());
    return out;
  }
  const float *r = image.band_data(0), *g = image.band_data(1), *b = image.band_data(2);
  for (std::size_t i = 0; i < image.band_size(); ++i)
    out.data()[i] = 0.299f * r[i] + 0.587f * g[i] + 0.114f * b[i];
  return out;
}

Features detect_features(const ImageF& chip, const FeatureOptions& options, const ImageU8& mask,
                         ChipOrigin origin) {
  if (chip.empty()) throw_usage_error("cannot detect features in an empty image");
  if (options.method == FeatureMethod::DiskLightGlue)
    throw_usage_error("disk-lightglue keypoints come from its network: use match_pair");
  if (!mask.empty() && (mask.width() != chip.width() || mask.height() != chip.height()))
    throw_usage_error("feature mask is ", mask.width(), " x ", mask.height(), " but the image is ",
                      chip.width(), " x ", chip.height());
  if (options.max_keypoints < 0)
    throw_usage_error("max keypoints must be >= 0 (0: all), got ", options.max_keypoints);
  const Window region = chip_region(chip, options, origin);
  const ImageF band = matching_band(crop(chip, region));
  ImageU8 gray = io::stretch_to_u8(band, options.stretch_low_percent, options.stretch_high_percent);
  const cv::Mat gray_view(gray.height(), gray.width(), CV_8U, gray.data());
  const cv::Mat allowed =
      detection_mask(band, mask.empty() ? mask : crop(mask, region), options.nodata_margin_px);

  Features raw;
  raw.method = options.method;
  try {
    make_detector(options.method, options.max_keypoints)
        ->detectAndCompute(gray_view, allowed, raw.keypoints, raw.descriptors);
  } catch (const cv::Exception& e) {
    throw_runtime_error("OpenCV ", to_string(options.method), " detection failed: ", e.what());
  }
  raw.origin = {static_cast<double>(origin.x) + region.x, static_cast<double>(origin.y) + region.y};
  if (options.method == FeatureMethod::Sift)
    for (cv::KeyPoint& k : raw.keypoints)
      k.pt -= cv::Point2f(kSiftUpsamplingBias, kSiftUpsamplingBias);
  return in_deterministic_order(std::move(raw), options.max_keypoints);
}

}  // namespace diastereo::match
