// rect.json or two images (include/diastereo/stereo/pair_input.hpp, docs/sgm-match.md, "Any
// rectified pair").
#include "diastereo/stereo/pair_input.hpp"

#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/rectify/sidecar.hpp"

namespace diastereo::stereo {
namespace fs = std::filesystem;

namespace {

bool opens_as_raster(const fs::path& path) {
  if (path.extension() == ".json") return false;
  try {
    io::raster_info(path);
    return true;
  } catch (const Error&) {
    return false;
  }
}

void check_source(const PairSource& s) {
  const bool images = !s.left.empty() || !s.right.empty();
  if (!s.rectification.empty() && images)
    throw_usage_error("give rect.json or the two rectified images LEFT RIGHT, not both");
  if (s.rectification.empty() && !images)
    throw_usage_error("give rect.json (from rpc-rectify) or the two rectified images LEFT RIGHT");
  if (images && (s.left.empty() || s.right.empty()))
    throw_usage_error("a rectified pair is two images, LEFT and RIGHT: only one was given");
}

ResolvedPair from_rectification(const fs::path& rect_json) {
  const rectify::RectifiedPair pair = rectify::read_rectification(rect_json);
  const rectify::Rectification& r = pair.rectification;
  ResolvedPair out;
  out.left_image = pair.left_image, out.right_image = pair.right_image;
  out.width = r.width, out.height = r.height;
  out.range = std::array<double, 2>{r.d_min, r.d_max};
  out.from_rectification = true;
  for (const auto& [path, bands] :
       {std::pair{out.left_image, &out.left_bands}, {out.right_image, &out.right_bands}}) {
    const io::RasterInfo info = io::raster_info(path);
    if (info.width != r.width || info.height != r.height)
      throw_input_error(path.string(), ": the image is ", info.width, "x", info.height,
                        " but rect.json says the rectified pair is ", r.width, "x", r.height);
    *bands = info.band_count();
  }
  return out;
}

ResolvedPair from_images(const PairSource& s) {
  const io::RasterInfo left = io::raster_info(s.left), right = io::raster_info(s.right);
  if (left.width != right.width || left.height != right.height)
    throw_input_error(s.right.string(), ": the right image is ", right.width, "x", right.height,
                      " but the left one (", s.left.string(), ") is ", left.width, "x", left.height,
                      ": a rectified pair has one size (rows are epipolar lines)");
  ResolvedPair out;
  out.left_image = fs::absolute(s.left), out.right_image = fs::absolute(s.right);
  out.width = left.width, out.height = left.height;
  out.left_bands = left.band_count(), out.right_bands = right.band_count();
  return out;
}

}  // namespace

PairSource pair_source(const std::vector<fs::path>& paths) {
  PairSource source;
  if (paths.size() == 1) {
    // An image alone would fail later as "not valid JSON"; say what was meant instead. Anything
    // else is read as rect.json, whose reader names what is wrong with it (exit 3).
    if (opens_as_raster(paths[0]))
      throw_usage_error(paths[0].string(),
                        " is an image, not a rect.json: to match two images rectified elsewhere "
                        "give both, LEFT RIGHT, with the disparity range (--range MIN MAX)");
    source.rectification = paths[0];
  } else if (paths.size() == 2)
    source.left = paths[0], source.right = paths[1];
  else
    throw_usage_error("give rect.json, or the two rectified images LEFT RIGHT; got ", paths.size(),
                      " paths");
  return source;
}

ResolvedPair resolve_pair(const PairSource& source) {
  check_source(source);
  if (source.nodata && !std::isfinite(*source.nodata))
    throw_usage_error("nodata must be a finite value, got ", *source.nodata);
  return source.rectification.empty() ? from_images(source)
                                      : from_rectification(source.rectification);
}

std::array<int, 2> search_range(const ResolvedPair& pair,
                                const std::optional<std::array<int, 2>>& requested) {
  if (requested) {
    if ((*requested)[0] > (*requested)[1])
      throw_usage_error("range: MIN must not exceed MAX, got [", (*requested)[0], ", ",
                        (*requested)[1], "]");
    return *requested;
  }
  if (!pair.range)
    throw_usage_error(
        "two images carry no disparity range: give it (--range MIN MAX, in pixels, with our "
        "sign: left (u, v) matches right (u - d, v))");
  const auto [d_min, d_max] = *pair.range;
  return {static_cast<int>(std::floor(d_min)), static_cast<int>(std::ceil(d_max))};
}

std::vector<fs::path> pair_files(const PairSource& source, const ResolvedPair& pair) {
  std::vector<fs::path> files{pair.left_image, pair.right_image};
  if (!source.rectification.empty()) files.push_back(source.rectification);
  return files;
}

nlohmann::json pair_inputs_json(const PairSource& source, const ResolvedPair& pair,
                                const fs::path& sidecar) {
  nlohmann::json inputs = nlohmann::json::object();
  if (!source.rectification.empty())
    inputs["rectification"] = io::path_for_sidecar(sidecar, fs::absolute(source.rectification));
  inputs["left_image"] = io::path_for_sidecar(sidecar, pair.left_image);
  inputs["right_image"] = io::path_for_sidecar(sidecar, pair.right_image);
  return inputs;
}

ImageF read_pair_image(const PairSource& source, const fs::path& path,
                       const std::vector<mask::MaskFile>& masks) {
  ImageF image = io::read_raster(path);
  if (!masks.empty())
    mask::ImageMask(masks, {image.width(), image.height()}, {})
        .blank(image, Window{0, 0, image.width(), image.height()});
  if (!source.nodata) return image;
  // Compared in float: the value as the file's type holds it, read into float32.
  const float nodata = static_cast<float>(*source.nodata);
  for (float& v : image.values())
    if (v == nodata) v = NAN;
  return image;
}

ImageF matching_band(const ImageF& image, int band, const fs::path& path) {
  if (band < 0 || band > image.bands())
    throw_input_error(path.string(), ": band ", band, " asked for, the image has ", image.bands(),
                      " band", image.bands() == 1 ? "" : "s");
  if (image.bands() == 1 && band <= 1) return image;
  ImageF out(image.width(), image.height());
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) {
      if (band > 0) {
        out(x, y) = image(x, y, band - 1);
        continue;
      }
      double sum = 0;  // NaN in any band makes the mean NaN: that pixel has no data
      for (int b = 0; b < image.bands(); ++b) sum += image(x, y, b);
      out(x, y) = static_cast<float>(sum / image.bands());
    }
  return out;
}

}  // namespace diastereo::stereo
