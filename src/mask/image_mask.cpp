// ImageMask: every file's layer burnt into the window asked for, each grown or shrunk by its
// own number of pixels (a distance transform, so a disc, not a square), then combined.

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "diastereo/core/error.hpp"
#include "internal.hpp"

namespace diastereo::mask {
namespace detail {

GroundHeight::GroundHeight(const MaskFile& mask, const Placement& placement, const io::GeoBox& box)
    : fixed_(mask.height), fallback_(placement.height) {
  if (fixed_ || placement.dem.empty()) return;
  try {
    dem_.emplace(placement.dem, box);
  } catch (const Error&) {
    // A DEM that does not reach the mask places it at the default height, as without a DEM:
    // the run's own DEM checks say where the DEM is missing.
  }
}

double GroundHeight::at(double lon, double lat) const {
  if (fixed_) return *fixed_;
  if (dem_)
    if (const std::optional<double> h = dem_->height(lon, lat)) return *h;
  return fallback_;
}

}  // namespace detail

namespace {

Window grown(const Window& w, int margin) {
  return {w.x - margin, w.y - margin, w.width + 2 * margin, w.height + 2 * margin};
}

// Grows (grow > 0) or shrinks (< 0) the excluded pixels of `m` by a disc of |grow| pixels.
void grow_by(ImageU8& m, int grow) {
  cv::Mat src(m.height(), m.width(), CV_8U);
  for (int y = 0; y < m.height(); ++y)
    for (int x = 0; x < m.width(); ++x)
      src.at<std::uint8_t>(y, x) = (m(x, y) != 0) == (grow > 0) ? 0 : 255;
  cv::Mat distance;  // to the nearest zero: an excluded pixel (grow), a kept one (shrink)
  cv::distanceTransform(src, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  const float reach = static_cast<float>(std::abs(grow)) + 1e-3f;
  for (int y = 0; y < m.height(); ++y)
    for (int x = 0; x < m.width(); ++x) {
      const bool near = distance.at<float>(y, x) <= reach;
      m(x, y) = grow > 0 ? near : (m(x, y) != 0 && !near);
    }
}

}  // namespace

ImageMask::ImageMask(const std::vector<MaskFile>& files, std::array<int, 2> image_size,
                     const Placement& placement)
    : files_(files) {
  for (const MaskFile& f : files) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(f.file, ec))
      throw_input_error(f.file.string(), ": mask file not found");
    std::shared_ptr<const Layer> layer = detail::open_vector_mask(f, image_size, placement);
    if (!layer) layer = detail::open_raster_mask(f, image_size, placement);
    if (!layer)
      throw_input_error(f.file.string(),
                        ": neither a raster GDAL reads nor a vector file OGR reads; a mask is a "
                        "raster (non-zero = excluded) or polygons (GeoJSON, GML, Shapefile...)");
    layers_.push_back(std::move(layer));
  }
}

namespace {

ImageU8 layer_excluded(const ImageMask::Layer& layer, int grow, const Window& window) {
  if (grow == 0) {
    ImageU8 out(window.width, window.height, 1, 0);
    layer.burn(out, window);
    return out;
  }
  const int margin = std::abs(grow) + 1;
  const Window wide = grown(window, margin);
  ImageU8 buffer(wide.width, wide.height, 1, 0);
  layer.burn(buffer, wide);
  grow_by(buffer, grow);
  ImageU8 out(window.width, window.height, 1, 0);
  for (int y = 0; y < window.height; ++y)
    for (int x = 0; x < window.width; ++x) out(x, y) = buffer(x + margin, y + margin);
  return out;
}

}  // namespace

ImageU8 ImageMask::excluded(const Window& window) const {
  ImageU8 out(std::max(0, window.width), std::max(0, window.height), 1, 0);
  if (window.empty()) return out;
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    const ImageU8 m = layer_excluded(*layers_[i], files_[i].grow_px, window);
    for (std::size_t k = 0; k < out.size(); ++k) out.data()[k] |= m.data()[k];
  }
  return out;
}

std::size_t ImageMask::blank(ImageF& pixels, const Window& window) const {
  if (empty()) return 0;
  if (pixels.width() != window.width || pixels.height() != window.height)
    throw_usage_error("mask window ", window.width, " x ", window.height, " but the pixels are ",
                      pixels.width(), " x ", pixels.height());
  const ImageU8 m = excluded(window);
  std::size_t count = 0;
  for (int y = 0; y < window.height; ++y)
    for (int x = 0; x < window.width; ++x)
      if (m(x, y)) {
        ++count;
        for (int b = 0; b < pixels.bands(); ++b) pixels(x, y, b) = NAN;
      }
  return count;
}

nlohmann::json describe(const ImageMask& mask, const Window& region) {
  nlohmann::json files = nlohmann::json::array();
  const double area = std::max(1.0, double(region.width) * region.height);
  std::size_t total = 0;
  constexpr int kRows = 512;  // a whole scene's region is described block by block
  std::vector<std::size_t> counts(mask.files().size(), 0);
  for (int y = region.y; y < region.y + region.height; y += kRows) {
    const Window block{region.x, y, region.width, std::min(kRows, region.y + region.height - y)};
    ImageU8 any(block.width, block.height, 1, 0);
    for (std::size_t i = 0; i < mask.files().size(); ++i) {
      const ImageU8 m = mask.excluded_by(i, block);
      for (std::size_t k = 0; k < m.size(); ++k) {
        counts[i] += m.data()[k] != 0;
        any.data()[k] |= m.data()[k];
      }
    }
    for (std::uint8_t v : any.values()) total += v != 0;
  }
  for (std::size_t i = 0; i < mask.files().size(); ++i) {
    nlohmann::json f = to_json(mask.files()[i]);
    f["kind"] = mask.kind(i);
    f["excluded_share"] = counts[i] / area;
    files.push_back(std::move(f));
  }
  return {{"files", files}, {"excluded_share", total / area}};
}

ImageU8 ImageMask::excluded_by(std::size_t i, const Window& window) const {
  return layer_excluded(*layers_.at(i), files_.at(i).grow_px, window);
}

std::string ImageMask::file_names() const {
  std::string names;
  for (const MaskFile& f : files_)
    names += (names.empty() ? "" : ", ") + f.file.filename().string();
  return names;
}

std::string ImageMask::kind(std::size_t i) const {
  return layers_.at(i)->kind();
}

}  // namespace diastereo::mask
