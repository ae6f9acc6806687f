#include "diastereo/dsm/quicklook.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "diastereo/io/quicklook.hpp"
#include "draw.hpp"

namespace diastereo::dsm {

std::array<std::uint8_t, 3> height_colour(double t) {
  struct Stop {
    double t;
    double r, g, b;
  };
  static const Stop kStops[] = {{0.00, 20, 90, 120},  {0.20, 40, 150, 80}, {0.45, 200, 210, 90},
                                {0.70, 180, 120, 50}, {0.88, 140, 90, 70}, {1.00, 250, 250, 250}};
  t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0;
  std::size_t k = 1;
  while (k + 1 < std::size(kStops) && t > kStops[k].t) ++k;
  const Stop& a = kStops[k - 1];
  const Stop& b = kStops[k];
  const double f = (t - a.t) / (b.t - a.t);
  auto mix = [&](double u, double v) {
    return static_cast<std::uint8_t>(std::lround(std::clamp(u + f * (v - u), 0.0, 255.0)));
  };
  return {mix(a.r, b.r), mix(a.g, b.g), mix(a.b, b.b)};
}

ImageF hillshade(const ImageF& dsm, double dx, double dy, double azimuth_deg, double altitude_deg) {
  const int w = dsm.width(), h = dsm.height();
  const double az = azimuth_deg * std::numbers::pi / 180,
               alt = altitude_deg * std::numbers::pi / 180;
  const double sun[3] = {std::sin(az) * std::cos(alt), std::cos(az) * std::cos(alt), std::sin(alt)};
  ImageF out(w, h, 1, std::numeric_limits<float>::quiet_NaN());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float centre = dsm(x, y);
      if (std::isnan(centre)) continue;
      auto z = [&](int i, int j) {
        i = std::clamp(x + i, 0, w - 1), j = std::clamp(y + j, 0, h - 1);
        const float v = dsm(i, j);
        return std::isnan(v) ? double(centre) : double(v);
      };
      // Horn's 3×3 derivatives, per column and per row (rows go south).
      const double dz_dcol =
          ((z(1, -1) + 2 * z(1, 0) + z(1, 1)) - (z(-1, -1) + 2 * z(-1, 0) + z(-1, 1))) / 8;
      const double dz_drow =
          ((z(-1, 1) + 2 * z(0, 1) + z(1, 1)) - (z(-1, -1) + 2 * z(0, -1) + z(1, -1))) / 8;
      const double p = dz_dcol / dx, q = -dz_drow / dy;  // dz/d(east), dz/d(north)
      const double dot = (-p * sun[0] - q * sun[1] + sun[2]) / std::sqrt(1 + p * p + q * q);
      out(x, y) = static_cast<float>(std::max(0.0, dot));
    }
  return out;
}

namespace {

constexpr draw::Colour kBlack{0, 0, 0}, kNoData{60, 60, 60};

// NaN-aware mean of block × block cells.
ImageF reduce(const ImageF& dsm, int block) {
  const int w = (dsm.width() + block - 1) / block, h = (dsm.height() + block - 1) / block;
  ImageF out(w, h, 1, std::numeric_limits<float>::quiet_NaN());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double sum = 0;
      int n = 0;
      for (int j = y * block; j < std::min(dsm.height(), (y + 1) * block); ++j)
        for (int i = x * block; i < std::min(dsm.width(), (x + 1) * block); ++i)
          if (std::isfinite(dsm(i, j))) sum += dsm(i, j), ++n;
      if (n) out(x, y) = static_cast<float>(sum / n);
    }
  return out;
}

std::pair<double, double> colour_range(const ImageF& dsm) {
  std::vector<float> finite;
  for (float v : dsm.values())
    if (std::isfinite(v)) finite.push_back(v);
  if (finite.empty()) return {0, 1};
  auto at = [&](double fraction) {
    const auto k = static_cast<std::ptrdiff_t>(fraction * (finite.size() - 1));
    std::nth_element(finite.begin(), finite.begin() + k, finite.end());
    return double(finite[k]);
  };
  const double lo = at(0.02), hi = at(0.98);
  return {lo, hi > lo ? hi : lo + 1};
}

std::string height_label(double value, double range) {
  char text[32];
  std::snprintf(text, sizeof text, range >= 20 ? "%.0f m" : "%.1f m", value);
  return text;
}

// The largest 1, 2 or 5 × 10^k not above `length`.
double nice_length(double length) {
  const double power = std::pow(10.0, std::floor(std::log10(length)));
  for (double step : {5.0, 2.0, 1.0})
    if (step * power <= length) return step * power;
  return power;
}

void draw_map(ImageU8& canvas, const ImageF& small, const ImageF& shade, int up, double lo,
              double hi) {
  const double sin_alt = std::sin(45 * std::numbers::pi / 180);
  for (int y = 0; y < small.height(); ++y)
    for (int x = 0; x < small.width(); ++x) {
      draw::Colour colour = kNoData;
      if (std::isfinite(small(x, y))) {
        colour = height_colour((small(x, y) - lo) / (hi - lo));
        const double light = std::clamp(0.25 + 0.75 * shade(x, y) / sin_alt, 0.0, 1.2);
        for (auto& c : colour) c = static_cast<std::uint8_t>(std::min(255.0, c * light));
      }
      draw::fill_rect(canvas, x * up, y * up, up, up, colour);
    }
}

void draw_scale_bar(ImageU8& canvas, int top, int map_width, double metres_per_pixel, int scale) {
  const double metres = nice_length(map_width / 4.0 * metres_per_pixel);
  const int length = std::max(1, static_cast<int>(std::lround(metres / metres_per_pixel)));
  draw::fill_rect(canvas, 10, top, length, 3 * scale, kBlack);
  draw::fill_rect(canvas, 10, top - 2 * scale, scale, 5 * scale, kBlack);
  draw::fill_rect(canvas, 10 + length - scale, top - 2 * scale, scale, 5 * scale, kBlack);
  char label[32];
  if (metres >= 1000)
    std::snprintf(label, sizeof label, "%g km", metres / 1000);
  else
    std::snprintf(label, sizeof label, "%g m", metres);
  draw::text(canvas, 10 + length + 4 * scale, top - 2 * scale, label, scale, kBlack);
}

void draw_legend(ImageU8& canvas, int left, int top, int height, double lo, double hi, int scale) {
  const int bar = 10 * scale;
  for (int j = 0; j < height; ++j)
    draw::fill_rect(canvas, left, top + j, bar, 1, height_colour(1.0 - double(j) / (height - 1)));
  const int label_x = left + bar + 3 * scale;
  const int half = draw::text_height(scale) / 2;
  for (int k = 0; k <= 4; ++k) {
    const int y = top + k * (height - 1) / 4;
    draw::text(canvas, label_x, y - half, height_label(hi - k * (hi - lo) / 4, hi - lo), scale,
               kBlack);
  }
}

}  // namespace

ImageU8 render_quicklook(const ImageF& dsm, const Grid& grid, int max_size) {
  const int size = std::max({1, dsm.width(), dsm.height()});
  const int block = size > max_size ? (size + max_size - 1) / max_size : 1;
  const ImageF small = block > 1 ? reduce(dsm, block) : dsm;
  const int up = std::max(1, (256 + size - 1) / size);
  const ImageF shade = hillshade(small, grid.dx * block, grid.dy * block);
  const auto [lo, hi] = colour_range(small);

  const int scale = 2;
  const int map_w = small.width() * up, map_h = small.height() * up;
  const int label_w = std::max(draw::text_width(height_label(lo, hi - lo), scale),
                               draw::text_width(height_label(hi, hi - lo), scale));
  const int legend_w = 15 + 10 * scale + 3 * scale + label_w + 10;
  const int bottom_h = 10 + draw::text_height(scale) + 10;
  ImageU8 canvas(map_w + legend_w, std::max(map_h, 120) + bottom_h, 3, 255);
  draw_map(canvas, small, shade, up, lo, hi);
  draw_scale_bar(canvas, map_h + 4 + 2 * scale, map_w, grid.dx * block / up, scale);
  draw_legend(canvas, map_w + 15, 10, std::max(map_h, 120) - 20, lo, hi, scale);
  return canvas;
}

void write_quicklook(const std::filesystem::path& path, const ImageF& dsm, const Grid& grid) {
  io::write_png(path, render_quicklook(dsm, grid));
}

}  // namespace diastereo::dsm
