// An image's RPC when the camera file describes a larger product: CNES crops and their .geom
// (include/diastereo/rpc/read.hpp, image_rpc; docs/rpc-info.md, "OSSIM .geom and CNES crops").

#include <cmath>
#include <system_error>

#include "diastereo/io/raster.hpp"
#include "diastereo/rpc/model.hpp"
#include "diastereo/rpc/read.hpp"
#include "read_detail.hpp"

namespace diastereo::rpc {
namespace fs = std::filesystem;

namespace detail {

std::optional<fs::path> geom_beside(const fs::path& image) {
  // OTB writes X.geom for X.tif; some tools append instead (X.tif.geom).
  for (const fs::path& candidate :
       {fs::path(image).replace_extension(".geom"), fs::path(image.string() + ".geom")}) {
    std::error_code error;
    if (fs::is_regular_file(candidate, error)) return candidate;
  }
  return std::nullopt;
}

namespace {

std::optional<std::array<double, 2>> pixel_offset_of(const io::RasterInfo& info) {
  if (!info.geotransform || !info.crs_wkt.empty()) return std::nullopt;
  const std::array<double, 6>& g = *info.geotransform;
  // GDAL's geotransform maps pixel corners: the crop's pixel centre (0.5, 0.5) is at
  // (x0 + 0.5, y0 + 0.5) in product corner coordinates, the product's pixel centre (x0, y0).
  const bool pixel_offset = g[1] == 1 && g[2] == 0 && g[4] == 0 && g[5] == 1;
  if (!pixel_offset || (g[0] == 0 && g[3] == 0)) return std::nullopt;
  if (!std::isfinite(g[0]) || !std::isfinite(g[3])) return std::nullopt;
  return std::array<double, 2>{g[0], g[3]};
}

}  // namespace

RpcModel shifted_to_crop(RpcModel model, const fs::path& image) {
  const io::RasterInfo info = io::raster_info(image);  // opened once for the offset and the size
  if (const auto offset = pixel_offset_of(info)) {
    model = cropped(model, (*offset)[0], (*offset)[1]);
    model.crop_offset = offset;
  }
  model.image_size = std::array<int, 2>{info.width, info.height};
  return model;
}

}  // namespace detail

std::optional<std::array<double, 2>> crop_pixel_offset(const fs::path& image) {
  return detail::pixel_offset_of(io::raster_info(image));
}

namespace {

// The vendor and OSSIM formats describe the product as delivered. rpcm's JSON is written for
// the image it goes with; ours says so when its model was shifted to a crop already (the
// corrected RPCs bundle-adjust writes for a crop: shifting them again would move them twice),
// and otherwise is the model as first read (its source_format).
bool describes_the_product(const RpcModel& model) {
  return !model.crop_offset && model.format != format_name::kRpcmJson;
}

}  // namespace

RpcModel image_rpc(const fs::path& image, const fs::path& rpc_file) {
  if (rpc_file.empty()) return read_rpc_from_raster(image);
  std::error_code error;
  if (fs::equivalent(image, rpc_file, error)) return read_rpc(rpc_file);
  RpcModel model = read_rpc(rpc_file);
  return describes_the_product(model) ? detail::shifted_to_crop(std::move(model), image) : model;
}

}  // namespace diastereo::rpc
