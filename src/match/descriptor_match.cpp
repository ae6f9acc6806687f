#include "diastereo/match/descriptor_match.hpp"

#include <algorithm>
#include <opencv2/features2d.hpp>
#include <opencv2/flann.hpp>
#include <tuple>

#include "band_match.hpp"
#include "diastereo/core/error.hpp"

namespace diastereo::match {
namespace {

using detail::Neighbours;

cv::Ptr<cv::DescriptorMatcher> make_matcher(FeatureMethod method, bool flann) {
  const bool binary = method == FeatureMethod::Akaze;
  if (!flann) return cv::BFMatcher::create(binary ? cv::NORM_HAMMING : cv::NORM_L2);
  if (binary)
    return cv::makePtr<cv::FlannBasedMatcher>(cv::makePtr<cv::flann::LshIndexParams>(6, 12, 1),
                                              cv::makePtr<cv::flann::SearchParams>(50));
  return cv::makePtr<cv::FlannBasedMatcher>(cv::makePtr<cv::flann::KDTreeIndexParams>(5),
                                            cv::makePtr<cv::flann::SearchParams>(50));
}

Neighbours nearest(const cv::Mat& query, const cv::Mat& train, FeatureMethod method,
                   const DescriptorMatchOptions& options, int k) {
  Neighbours out;
  try {
    const cv::Ptr<cv::DescriptorMatcher> matcher = make_matcher(method, options.flann);
    // FLANN draws its random trees / hash functions from the thread's cv::theRNG() while it
    // builds the index inside knnMatch: a fixed seed makes the index, and the result, repeatable.
    cv::setRNGSeed(static_cast<int>(options.seed & 0x7fffffff));
    matcher->knnMatch(query, train, out, k);
  } catch (const cv::Exception& e) {
    throw_runtime_error("OpenCV descriptor matching failed: ", e.what());
  }
  out.resize(static_cast<std::size_t>(query.rows));
  return out;
}

double ratio_score(const std::vector<cv::DMatch>& candidates) {
  if (candidates.size() < 2) return 1.0;
  const double d2 = candidates[1].distance;
  return d2 > 0 ? 1.0 - candidates[0].distance / d2 : 0.0;
}

bool passes_ratio(const std::vector<cv::DMatch>& candidates, double ratio) {
  if (candidates.empty()) return false;
  if (candidates.size() < 2 || ratio >= 1) return true;
  return candidates[0].distance < ratio * candidates[1].distance;
}

}  // namespace

void sort_matches(Matches& matches) {
  std::sort(matches.begin(), matches.end(), [](const Match& a, const Match& b) {
    return std::make_tuple(a.left.y, a.left.x, a.right.y, a.right.x, -a.score) <
           std::make_tuple(b.left.y, b.left.x, b.right.y, b.right.x, -b.score);
  });
}

Matches match_descriptors(const Features& left, const Features& right,
                          const DescriptorMatchOptions& options, DescriptorMatchCounts* counts) {
  if (left.method != right.method)
    throw_usage_error("cannot match ", to_string(left.method), " descriptors with ",
                      to_string(right.method), " descriptors");
  if (!(options.ratio > 0)) throw_usage_error("ratio must be > 0, got ", options.ratio);
  DescriptorMatchCounts local;
  DescriptorMatchCounts& n = counts ? *counts : local;
  n = {};
  if (left.size() == 0 || right.size() == 0) return {};

  if (options.row_band_px < 0)
    throw_usage_error("row band must be >= 0 px, got ", options.row_band_px);
  const bool band = options.row_band_px > 0;
  const Neighbours forward =
      band ? detail::nearest_in_band(left, right, options.row_band_px, 2)
           : nearest(left.descriptors, right.descriptors, left.method, options, 2);
  Neighbours backward;
  if (options.mutual)
    backward = band ? detail::nearest_in_band(right, left, options.row_band_px, 1)
                    : nearest(right.descriptors, left.descriptors, left.method, options, 1);

  Matches out;
  for (std::size_t i = 0; i < forward.size(); ++i) {
    if (!passes_ratio(forward[i], options.ratio)) continue;
    ++n.after_ratio;
    const auto j = static_cast<std::size_t>(forward[i][0].trainIdx);
    if (options.mutual &&
        (backward[j].empty() || static_cast<std::size_t>(backward[j][0].trainIdx) != i))
      continue;
    ++n.after_mutual;
    out.push_back({left.point(i), right.point(j), ratio_score(forward[i])});
  }
  sort_matches(out);
  return out;
}

}  // namespace diastereo::match
