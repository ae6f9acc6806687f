#include "diastereo/match/draw.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "diastereo/core/error.hpp"
#include "diastereo/io/quicklook.hpp"

namespace diastereo::match {
namespace {

// The chip as an 8-bit RGB cv::Mat, shrunk by `scale`.
cv::Mat chip_picture(const MatchImage& image, double scale) {
  ImageU8 grey = io::stretch_to_u8(matching_band(image.pixels));
  const cv::Mat view(grey.height(), grey.width(), CV_8U, grey.data());
  cv::Mat rgb;
  cv::cvtColor(view, rgb, cv::COLOR_GRAY2RGB);
  if (scale < 1) cv::resize(rgb, rgb, cv::Size(), scale, scale, cv::INTER_AREA);
  return rgb;
}

// Well-separated hues that do not depend on anything but the match's index.
cv::Scalar colour_of(std::size_t index) {
  const double hue = std::fmod(static_cast<double>(index) * 0.618033988749895, 1.0) * 6.0;
  const double f = hue - std::floor(hue);
  const double rgb[6][3] = {{1, f, 0},     {1 - f, 1, 0}, {0, 1, f},
                            {0, 1 - f, 1}, {f, 0, 1},     {1, 0, 1 - f}};
  const double* c = rgb[static_cast<int>(hue) % 6];
  return {55 + 200 * c[0], 55 + 200 * c[1], 55 + 200 * c[2]};
}

// A full-image point in canvas pixels (pixel centres stay centres under the scale).
cv::Point2d on_canvas(const Point2& p, const ChipOrigin& origin, double scale, double x_offset) {
  return {(p.x - origin.x + 0.5) * scale - 0.5 + x_offset, (p.y - origin.y + 0.5) * scale - 0.5};
}

ImageU8 to_bands(const cv::Mat& rgb) {
  ImageU8 out(rgb.cols, rgb.rows, 3);
  for (int y = 0; y < rgb.rows; ++y)
    for (int x = 0; x < rgb.cols; ++x)
      for (int b = 0; b < 3; ++b) out(x, y, b) = rgb.at<cv::Vec3b>(y, x)[b];
  return out;
}

}  // namespace

ImageU8 draw_matches(const MatchImage& left, const MatchImage& right, const Matches& matches,
                     const DrawOptions& options) {
  const int max_side = options.max_side;
  if (max_side < 16) throw_usage_error("match picture size must be >= 16 px, got ", max_side);
  const int width = left.pixels.width() + right.pixels.width();
  const int height = std::max(left.pixels.height(), right.pixels.height());
  const double scale = std::min(1.0, static_cast<double>(max_side) / std::max(width, height));
  const cv::Mat l = chip_picture(left, scale), r = chip_picture(right, scale);
  cv::Mat canvas(std::max(l.rows, r.rows), l.cols + r.cols, CV_8UC3, cv::Scalar::all(0));
  l.copyTo(canvas(cv::Rect(0, 0, l.cols, l.rows)));
  r.copyTo(canvas(cv::Rect(l.cols, 0, r.cols, r.rows)));
  // cv::line takes integer points: draw at 1/16 px with 4 fractional bits.
  constexpr int kShift = 4;
  const auto fixed = [](const cv::Point2d& p) {
    return cv::Point(static_cast<int>(std::lround(p.x * (1 << kShift))),
                     static_cast<int>(std::lround(p.y * (1 << kShift))));
  };
  const std::size_t shown =
      options.max_lines == 0 ? matches.size() : std::min(matches.size(), options.max_lines);
  for (std::size_t k = 0; k < shown; ++k) {
    const std::size_t i = k * matches.size() / shown;
    const cv::Point a = fixed(on_canvas(matches[i].left, left.origin, scale, 0));
    const cv::Point b = fixed(on_canvas(matches[i].right, right.origin, scale, l.cols));
    const cv::Scalar colour = colour_of(k);
    cv::line(canvas, a, b, colour, 1, cv::LINE_AA, kShift);
    cv::circle(canvas, a, 3 << kShift, colour, 1, cv::LINE_AA, kShift);
    cv::circle(canvas, b, 3 << kShift, colour, 1, cv::LINE_AA, kShift);
  }
  return to_bands(canvas);
}

void write_match_png(const std::filesystem::path& path, const MatchImage& left,
                     const MatchImage& right, const Matches& matches, const DrawOptions& options) {
  io::write_png(path, draw_matches(left, right, matches, options));
}

}  // namespace diastereo::match
