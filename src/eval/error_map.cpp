#include "diastereo/eval/error_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace diastereo::eval {

namespace {

constexpr int kBarHeight = 12, kTextHeight = 16;
constexpr std::uint8_t kGrey = 128;

// Blue (−1) → white (0) → red (+1).
std::array<std::uint8_t, 3> diverging(double t) {
  t = std::clamp(t, -1.0, 1.0);
  const auto fade = [](double a) { return static_cast<std::uint8_t>(std::lround(255 * (1 - a))); };
  if (t < 0) return {fade(-t * 0.85), fade(-t * 0.6), 255};
  return {255, fade(t * 0.6), fade(t * 0.85)};
}

void put_label(cv::Mat& canvas, const std::string& text, int x, int align) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_PLAIN, 0.9, 1, &baseline);
  const int left = std::clamp(align < 0   ? x
                              : align > 0 ? x - size.width
                                          : x - size.width / 2,
                              0, std::max(0, canvas.cols - size.width));
  cv::putText(canvas, text, {left, canvas.rows - 4}, cv::FONT_HERSHEY_PLAIN, 0.9,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

std::string metres(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%+g m", v);
  return v == 0 ? "0 m" : text;
}

}  // namespace

double error_picture_range(const ImageF& error) {
  std::vector<float> a;
  for (float e : error.values())
    if (std::isfinite(e)) a.push_back(std::abs(e));
  if (a.empty()) return 1.0;
  const std::size_t k = static_cast<std::size_t>(0.98 * (a.size() - 1));
  std::nth_element(a.begin(), a.begin() + k, a.end());
  const double p = std::max(0.5, double(a[k]));
  const double step = std::pow(10.0, std::floor(std::log10(p)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * step >= p) return m * step;
  return 10 * step;
}

ImageU8 error_picture(const ImageF& error, double range_m) {
  const int w = std::max(error.width(), 120), h = error.height() + kBarHeight + kTextHeight + 4;
  cv::Mat canvas(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int y = 0; y < error.height(); ++y)
    for (int x = 0; x < error.width(); ++x) {
      const float e = error(x, y);
      const auto c = std::isfinite(e) ? diverging(e / range_m)
                                      : std::array<std::uint8_t, 3>{kGrey, kGrey, kGrey};
      canvas.at<cv::Vec3b>(y, x) = {c[0], c[1], c[2]};
    }
  const int bar_top = error.height() + 2;
  for (int x = 0; x < w; ++x) {
    const auto c = diverging(2.0 * x / std::max(1, w - 1) - 1.0);
    for (int y = bar_top; y < bar_top + kBarHeight; ++y)
      canvas.at<cv::Vec3b>(y, x) = {c[0], c[1], c[2]};
  }
  put_label(canvas, metres(-range_m), 0, -1);
  put_label(canvas, w >= 320 ? "0 m   (grey: not compared)" : "0", w / 2, 0);
  put_label(canvas, metres(range_m), w - 1, 1);
  ImageU8 out(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int b = 0; b < 3; ++b) out(x, y, b) = canvas.at<cv::Vec3b>(y, x)[b];
  return out;
}

}  // namespace diastereo::eval
