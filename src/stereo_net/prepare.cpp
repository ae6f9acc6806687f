// MonSter's input preparation (docs/design/monster-contract.md §2.2) and the centred replicate
// padding.
#include "diastereo/stereo_net/prepare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "diastereo/net/error.hpp"

namespace diastereo::stereo_net {
namespace {

using diastereo::net::NetErrorKind;
using diastereo::net::throw_net_error;

// The bands the network sees, NaN already 0: pan copied, the first `channels` of the rest.
PlanarImage select_channels(const PlanarImage& image, int channels) {
  if (image.channels == 2 || image.channels < 1)
    throw_net_error(NetErrorKind::Input, "a ", image.channels,
                    "-band image cannot be fed to a stereo network: give 1 band (panchromatic) "
                    "or at least 3");
  PlanarImage out{image.width, image.height, channels, {}};
  const std::size_t band = static_cast<std::size_t>(image.width) * image.height;
  out.data.resize(band * channels);
  for (int c = 0; c < channels; ++c) {
    const float* source = image.data.data() + band * (image.channels == 1 ? 0 : c);
    std::transform(source, source + band, out.data.begin() + band * c,
                   [](float v) { return std::isnan(v) ? 0.f : v; });
  }
  return out;
}

// The value at fraction p of the sorted finite values (nearest rank, as numpy's "lower").
double percentile(std::vector<float> values, double percent) {
  if (values.empty()) return 0;
  const auto rank = static_cast<std::size_t>(
      std::floor(std::clamp(percent, 0.0, 100.0) / 100.0 * (values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + rank, values.end());
  return values[rank];
}

NormalizationStats paper_stats(const PlanarImage& image) {
  float low = std::numeric_limits<float>::infinity(), high = -low;
  for (const float v : image.data) low = std::min(low, v), high = std::max(high, v);
  if (high == 255.f) return {"divide-255", 0.0, 255.0};
  return {"min-max", low, high};
}

NormalizationStats percentile_stats(const PlanarImage& original, const Normalization& n) {
  std::vector<float> finite;
  finite.reserve(original.data.size());
  const int used = original.channels == 1 ? 1 : std::min(original.channels, 3);
  const std::size_t band = static_cast<std::size_t>(original.width) * original.height;
  for (std::size_t i = 0; i < band * used; ++i)
    if (std::isfinite(original.data[i])) finite.push_back(original.data[i]);
  return {"percentile", percentile(finite, n.low_percent), percentile(finite, n.high_percent)};
}

}  // namespace

Normalization parse_normalization(const std::string& text) {
  if (text == "paper") return {};
  const std::string prefix = "percentile:";
  if (text.rfind(prefix, 0) == 0) {
    const std::string rest = text.substr(prefix.size());
    const auto comma = rest.find(',');
    if (comma != std::string::npos) {
      char* end_low = nullptr;
      char* end_high = nullptr;
      const std::string low = rest.substr(0, comma), high = rest.substr(comma + 1);
      const double p1 = std::strtod(low.c_str(), &end_low);
      const double p2 = std::strtod(high.c_str(), &end_high);
      if (!low.empty() && !high.empty() && *end_low == '\0' && *end_high == '\0' && p1 >= 0 &&
          p1 < p2 && p2 <= 100)
        return {Normalization::Rule::Percentile, p1, p2};
    }
  }
  throw_net_error(NetErrorKind::Usage,
                  "normalisation must be \"paper\" or \"percentile:P1,P2\" with 0 <= P1 < P2 <= "
                  "100, not \"",
                  text, "\"");
}

PlanarImage prepare_image(const PlanarImage& image, const StereoMetadata& metadata,
                          const Normalization& normalization, NormalizationStats* stats) {
  const std::size_t expected = static_cast<std::size_t>(std::max(image.width, 0)) *
                               std::max(image.height, 0) * std::max(image.channels, 0);
  if (image.width <= 0 || image.height <= 0 || image.data.size() != expected)
    throw_net_error(NetErrorKind::Usage, "image buffer of ", image.width, "x", image.height, "x",
                    image.channels, " holds ", image.data.size(), " values");
  PlanarImage out = select_channels(image, metadata.channels);
  const NormalizationStats s = normalization.rule == Normalization::Rule::Paper
                                   ? paper_stats(out)
                                   : percentile_stats(image, normalization);
  // (x − min)/(max − min + 1e−12) as evaluate_all.py; in float64, then stored as float32.
  const double epsilon = s.rule == "min-max" ? 1e-12 : 0.0;
  const double span = std::max(s.high - s.low, 0.0) + epsilon;
  const double out_low = metadata.value_range[0];
  const double out_span = static_cast<double>(metadata.value_range[1]) - out_low;
  const bool clip = s.rule == "percentile";
  for (float& v : out.data) {
    double unit = span > 0 ? (v - s.low) / span : 0.0;
    if (clip) unit = std::clamp(unit, 0.0, 1.0);
    v = static_cast<float>(unit * out_span + out_low);
  }
  if (stats) *stats = s;
  return out;
}

PlanarImage pad_window(const PlanarImage& image, const Window& window, int shape_width,
                       int shape_height) {
  const int left = (shape_width - window.width) / 2, top = (shape_height - window.height) / 2;
  PlanarImage out{shape_width, shape_height, image.channels, {}};
  out.data.resize(static_cast<std::size_t>(shape_width) * shape_height * image.channels);
  std::size_t i = 0;
  for (int c = 0; c < image.channels; ++c) {
    for (int y = 0; y < shape_height; ++y) {
      const int sy = window.y + std::clamp(y - top, 0, window.height - 1);
      for (int x = 0; x < shape_width; ++x) {
        const int sx = window.x + std::clamp(x - left, 0, window.width - 1);
        out.data[i++] = image.at(c, sx, sy);
      }
    }
  }
  return out;
}

}  // namespace diastereo::stereo_net
