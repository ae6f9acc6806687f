#include "diastereo/eval/ground_truth.hpp"

#include <algorithm>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/io/raster.hpp"

namespace diastereo::eval {
namespace fs = std::filesystem;

namespace {

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// <AOI>_DSM.tif → <AOI>_<what>; gt_dsm.tif → gt_cls.tif (synth-scene's plain layout).
fs::path sibling(const fs::path& dsm, const std::string& dfc_suffix, const std::string& plain) {
  const std::string name = dsm.filename().string();
  if (ends_with(name, "_DSM.tif"))
    return dsm.parent_path() / (name.substr(0, name.size() - 8) + dfc_suffix);
  if (name == "gt_dsm.tif" && !plain.empty()) return dsm.parent_path() / plain;
  return {};
}

Grid ground_truth_grid(const fs::path& dsm, const GroundTruthOptions& o, std::string& source) {
  const io::RasterInfo info = io::raster_info(dsm);
  const std::optional<int> epsg = o.epsg ? o.epsg : dfc_city_epsg(dsm.filename().string());
  if (info.geotransform && (!info.crs_wkt.empty() || epsg)) {
    source = "geotiff";
    return read_grid(dsm, epsg);
  }
  fs::path txt = o.dfc_txt.empty() ? sibling(dsm, "_DSM.txt", "") : o.dfc_txt;
  if (txt.empty() || !fs::exists(txt))
    throw_input_error(dsm.string(), ": the GT has no ",
                      info.geotransform ? "CRS" : "georeferencing",
                      " and no DFC2019 <AOI>_DSM.txt was found beside it (give --gt-txt)");
  if (!epsg)
    throw_input_error(dsm.string(),
                      ": the GT has no CRS and its name has no DFC city prefix "
                      "(JAX, OMA): give --gt-epsg");
  Grid g = grid_from_dfc_txt(txt, *epsg);
  if (g.width != info.width || g.height != info.height)
    throw_input_error(txt.string(), ": says the grid is ", g.width, "x", g.height, " but ",
                      dsm.string(), " is ", info.width, "x", info.height);
  source = txt.string();
  return g;
}

ImageF read_dsm_counting_nodata(const fs::path& dsm, const GroundTruthOptions& o,
                                NodataCounts& counts) {
  const io::RasterInfo info = io::raster_info(dsm);
  if (info.band_count() != 1)
    throw_input_error(dsm.string(), ": a GT DSM must have 1 band, it has ", info.band_count());
  const std::optional<double> declared = info.bands[0].nodata;
  const Image<double> raw = io::read_raster_as<double>(dsm);
  ImageF out(raw.width(), raw.height(), 1, NAN);
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const double v = raw.data()[i];
    if (std::isnan(v)) {
      ++counts.nan;
    } else if (declared && !std::isnan(*declared) && v == *declared) {
      ++counts.declared;
    } else if (std::find(o.sentinels.begin(), o.sentinels.end(), v) != o.sentinels.end()) {
      ++counts.sentinel;
    } else if (!std::isfinite(v)) {
      ++counts.nan;  // ±inf: no height either
    } else {
      out.data()[i] = static_cast<float>(v);
    }
  }
  return out;
}

Image<std::uint8_t> read_classes(const fs::path& path) {
  const ImageF cls = io::read_raster(path, {{1}, std::nullopt});
  Image<std::uint8_t> out(cls.width(), cls.height(), 1, kClassNone);
  for (std::size_t i = 0; i < cls.size(); ++i) {
    const float v = cls.data()[i];
    if (std::isfinite(v) && v >= 0 && v <= 254) out.data()[i] = static_cast<std::uint8_t>(v);
  }
  return out;
}

}  // namespace

Image<std::uint8_t> resize_nearest(const Image<std::uint8_t>& in, int width, int height) {
  Image<std::uint8_t> out(width, height);
  const double sx = double(in.width()) / width, sy = double(in.height()) / height;
  for (int r = 0; r < height; ++r) {
    const long y = std::clamp<long>(std::lround((r + 0.5) * sy - 0.5), 0, in.height() - 1);
    for (int c = 0; c < width; ++c) {
      const long x = std::clamp<long>(std::lround((c + 0.5) * sx - 0.5), 0, in.width() - 1);
      out(c, r) = in(static_cast<int>(x), static_cast<int>(y));
    }
  }
  return out;
}

GroundTruth read_ground_truth(const fs::path& dsm, const GroundTruthOptions& options) {
  GroundTruth gt;
  gt.grid = ground_truth_grid(dsm, options, gt.grid_source);
  gt.dsm = read_dsm_counting_nodata(dsm, options, gt.nodata);
  if (options.no_classes) return gt;
  fs::path cls = options.classes;
  if (cls.empty()) {
    cls = sibling(dsm, "_CLS.tif", "gt_cls.tif");
    if (cls.empty() || !fs::exists(cls)) return gt;
  }
  Image<std::uint8_t> classes = read_classes(cls);
  gt.classes_size = {classes.width(), classes.height()};
  if (classes.width() != gt.dsm.width() || classes.height() != gt.dsm.height()) {
    classes = resize_nearest(classes, gt.dsm.width(), gt.dsm.height());
    gt.classes_resized = true;
  }
  gt.classes = std::move(classes);
  gt.classes_path = cls;
  return gt;
}

}  // namespace diastereo::eval
