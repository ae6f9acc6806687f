#include "diastereo/match/learned.hpp"

#include <cmath>
#include <filesystem>

#include "diastereo/core/error.hpp"
#include "diastereo/io/quicklook.hpp"
#include "diastereo/match/descriptor_match.hpp"
#include "diastereo/match/features.hpp"
#include "diastereo/net/error.hpp"
#include "diastereo/net/runners.hpp"

namespace diastereo::match {

namespace {

ErrorKind error_kind(net::NetErrorKind kind) {
  switch (kind) {
    case net::NetErrorKind::Usage: return ErrorKind::Usage;
    case net::NetErrorKind::Input: return ErrorKind::Input;
    case net::NetErrorKind::Resource: return ErrorKind::Resource;
    default: return ErrorKind::Runtime;
  }
}

// The network sees one band replicated to its channel count by the runner, in the image's
// own range (the stretch is robust, as for SIFT; docs/architecture.md §5 metadata says the rest).
match_net::ImageBuffer to_buffer(const ImageF& image) {
  const ImageF band = matching_band(image);
  const ImageU8 bytes = io::stretch_to_u8(band);
  match_net::ImageBuffer buffer;
  buffer.width = band.width(), buffer.height = band.height(), buffer.channels = 1;
  buffer.data.assign(bytes.values().begin(), bytes.values().end());
  buffer.range = {0.f, 255.f};
  return buffer;
}

std::vector<float> to_mask(const MatchImage& image) {
  std::vector<float> mask;
  if (!image.mask.empty()) mask.assign(image.mask.values().begin(), image.mask.values().end());
  // NaN pixels (outside a rectified canvas) host no keypoints, as for SIFT.
  const ImageF band = matching_band(image.pixels);
  if (mask.empty()) mask.assign(band.band_size(), 1.f);
  for (std::size_t i = 0; i < band.band_size(); ++i)
    if (!std::isfinite(band.data()[i])) mask[i] = 0.f;
  return mask;
}

LearnedFeatures full_image_features(const match_net::Keypoints& k, const MatchImage& image) {
  LearnedFeatures f;
  for (std::size_t i = 0; i < k.size(); ++i)
    f.keypoints.push_back(
        {k.xy[2 * i] + double(image.origin.x), k.xy[2 * i + 1] + double(image.origin.y)});
  f.scores = k.scores;
  f.descriptors = k.descriptors;
  f.dim = k.dim;
  return f;
}

}  // namespace

bool learned_matching_available() {
  return net::torch_runners_built();
}

MatchResult learned_candidates(const MatchImage& left, const MatchImage& right,
                               const LearnedOptions& options,
                               std::array<LearnedFeatures, 2>* features) {
  if (options.model.empty())
    throw_usage_error(
        "learned matching needs a model file (the option model: an export of "
        "scripts/export_lightglue.py)");
  try {
    // A build without LibTorch says so first: the model file is not what is missing.
    const net::TorchRunners& runners = net::torch_runners();
    if (!std::filesystem::exists(options.model))
      throw_input_error(options.model, ": model file not found");
    const auto extractor =
        runners.keypoints(options.model, options.device, {options.max_keypoints, ""});
    const auto matcher = runners.matcher(options.model, options.device, {});
    const std::vector<float> mask_left = to_mask(left), mask_right = to_mask(right);
    const match_net::Keypoints a = extractor->run(to_buffer(left.pixels), mask_left);
    const match_net::Keypoints b = extractor->run(to_buffer(right.pixels), mask_right);
    const match_net::Matches m = matcher->match(a, b, options.threshold);
    if (features) *features = {full_image_features(a, left), full_image_features(b, right)};
    MatchResult result;
    result.stats.method = "disk-lightglue";
    result.stats.keypoints_left = a.scores.size();
    result.stats.keypoints_right = b.scores.size();
    for (std::size_t i = 0; i < m.size(); ++i) {
      const auto [ia, ib] = m.pairs[i];
      // Chip coordinates back to full-image coordinates.
      result.matches.push_back(
          {{a.xy[2 * ia] + double(left.origin.x), a.xy[2 * ia + 1] + double(left.origin.y)},
           {b.xy[2 * ib] + double(right.origin.x), b.xy[2 * ib + 1] + double(right.origin.y)},
           m.scores[i]});
    }
    result.stats.after_ratio = result.stats.after_mutual = result.matches.size();
    sort_matches(result.matches);
    return result;
  } catch (const net::NetError& e) {
    throw Error(error_kind(e.kind()), cat(options.model, ": ", e.what()));
  }
}

}  // namespace diastereo::match
