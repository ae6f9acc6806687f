// Exact nearest neighbours restricted to a band of rows: on a rectified pair a true match lies
// on (nearly) the same row, so only the keypoints of the other image within ±band rows are
// candidates. That is a few per cent of them on a whole image, which makes the exact search
// tens of times cheaper than brute force, and the ratio test then compares a match with its
// epipolar rivals only, so more true matches pass it.

#include "band_match.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <opencv2/core/hal/hal.hpp>

namespace diastereo::match::detail {
namespace {

// OpenCV's SIMD kernels: the same sums as BFMatcher's, so the same distances.
float l2(const float* a, const float* b, int n) {
  return std::sqrt(cv::hal::normL2Sqr_(a, b, n));
}

float hamming(const std::uint8_t* a, const std::uint8_t* b, int n) {
  return static_cast<float>(cv::hal::normHamming(a, b, n));
}

}  // namespace

Neighbours nearest_in_band(const Features& query, const Features& train, double band_px, int k) {
  const bool binary = query.descriptors.type() == CV_8U;
  const int dims = query.descriptors.cols;
  std::vector<int> order(train.size());
  std::iota(order.begin(), order.end(), 0);
  std::vector<double> ys(train.size());
  for (std::size_t j = 0; j < train.size(); ++j) ys[j] = train.point(j).y;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return ys[a] < ys[b]; });
  std::vector<double> sorted_y(order.size());
  for (std::size_t j = 0; j < order.size(); ++j) sorted_y[j] = ys[order[j]];

  Neighbours out(query.size());
  const int n = static_cast<int>(query.size());
#pragma omp parallel for schedule(dynamic, 64)
  for (int i = 0; i < n; ++i) {
    const double y = query.point(std::size_t(i)).y;
    const auto first = std::lower_bound(sorted_y.begin(), sorted_y.end(), y - band_px);
    const auto last = std::upper_bound(sorted_y.begin(), sorted_y.end(), y + band_px);
    // The k best, ties broken by the lower train index: the same whatever the thread count.
    std::vector<cv::DMatch> best;
    for (auto it = first; it != last; ++it) {
      const int j = order[std::size_t(it - sorted_y.begin())];
      const float d =
          binary ? hamming(query.descriptors.ptr<std::uint8_t>(i),
                           train.descriptors.ptr<std::uint8_t>(j), dims)
                 : l2(query.descriptors.ptr<float>(i), train.descriptors.ptr<float>(j), dims);
      const cv::DMatch m(i, j, d);
      const auto worse = [](const cv::DMatch& a, const cv::DMatch& b) {
        return a.distance < b.distance || (a.distance == b.distance && a.trainIdx < b.trainIdx);
      };
      if (int(best.size()) < k) {
        best.insert(std::upper_bound(best.begin(), best.end(), m, worse), m);
      } else if (worse(m, best.back())) {
        best.pop_back();
        best.insert(std::upper_bound(best.begin(), best.end(), m, worse), m);
      }
    }
    out[std::size_t(i)] = std::move(best);
  }
  return out;
}

}  // namespace diastereo::match::detail
