// RPCs as GDAL sees them: the "RPC" metadata domain of a raster. GDAL is only a reader here
// (docs/architecture.md §3): its RPC transformer uses another pixel convention and is never called.
// GDAL hands values over as text: sidecar strings verbatim, but GeoTIFF RPC tag doubles printed
// with %.15g (GDAL 3.6), so a tag value needing 16-17 digits arrives rounded by up to 5e-15
// relative. That is invisible geometrically, but it is why a model read through GDAL may differ
// in the last bits from the same model read from a vendor file or our JSON.

#include <cpl_error.h>
#include <cpl_string.h>
#include <gdal.h>

#include <array>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "diastereo/core/error.hpp"
#include "diastereo/io/gdal.hpp"
#include "diastereo/rpc/read.hpp"
#include "read_detail.hpp"

namespace diastereo::rpc {
namespace {

struct DatasetCloser {
  void operator()(void* dataset) const { GDALClose(static_cast<GDALDatasetH>(dataset)); }
};
using Dataset = std::unique_ptr<void, DatasetCloser>;

// Opens read-only without letting GDAL print: a failure becomes our own one-line error.
Dataset open_raster(const std::filesystem::path& image, std::string& gdal_message) {
  io::ensure_gdal_registered();
  CPLPushErrorHandler(CPLQuietErrorHandler);
  CPLErrorReset();
  Dataset dataset(
      GDALOpenEx(image.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr));
  gdal_message = CPLGetLastErrorMsg();
  CPLPopErrorHandler();
  return dataset;
}

std::map<std::string, std::string> metadata_map(CSLConstList list) {
  std::map<std::string, std::string> out;
  for (CSLConstList item = list; item && *item; ++item) {
    char* key = nullptr;
    const char* value = CPLParseNameValue(*item, &key);
    if (key && value) out[key] = value;
    CPLFree(key);
  }
  return out;
}

const std::string& required_item(const std::map<std::string, std::string>& metadata,
                                 const char* key, const std::string& source) {
  const auto it = metadata.find(key);
  if (it == metadata.end()) throw_input_error(source, ": RPC metadata item ", key, " is missing");
  return it->second;
}

}  // namespace

RpcModel rpc_from_metadata(const std::map<std::string, std::string>& metadata,
                           const std::string& source) {
  RpcModel model;
  for (const detail::ScalarField& f : detail::kScalarFields)
    model.*f.member =
        detail::parse_quantity(required_item(metadata, f.gdal, source), source, f.gdal);
  for (const detail::PolynomialField& f : detail::kPolynomialFields)
    model.*f.member =
        detail::parse_coefficients(required_item(metadata, f.gdal, source), source, f.gdal);
  model.format = format_name::kGdalMetadata;
  return detail::validated(std::move(model), source);
}

namespace detail {

std::optional<RpcModel> rpc_from_gdal_raster(const std::filesystem::path& image,
                                             std::string* gdal_message) {
  const std::string source = image.string();
  require_readable_file(image);
  std::string message;
  const Dataset dataset = open_raster(image, message);
  if (gdal_message) *gdal_message = message;
  if (!dataset) return std::nullopt;
  const auto handle = static_cast<GDALDatasetH>(dataset.get());
  CSLConstList rpc = GDALGetMetadata(handle, "RPC");
  if (!rpc || !*rpc) {
    // The OSSIM keyword list OTB and CARS keep beside an image (GDAL does not read it).
    if (const std::optional<std::filesystem::path> geom = geom_beside(image))
      return shifted_to_crop(read_ossim_geom(*geom), image);
    throw_input_error(source, ": GDAL opens it (",
                      GDALGetDriverShortName(GDALGetDatasetDriver(handle)),
                      " driver) but finds no RPC metadata: no RPC tags, and no .RPB, _RPC.TXT, "
                      "RPC_*.XML or .geom beside it");
  }
  RpcModel model = rpc_from_metadata(metadata_map(rpc), source);
  model.image_size = std::array<int, 2>{GDALGetRasterXSize(handle), GDALGetRasterYSize(handle)};
  return model;
}

}  // namespace detail

RpcModel read_rpc_from_raster(const std::filesystem::path& image) {
  std::string gdal_message;
  std::optional<RpcModel> model = detail::rpc_from_gdal_raster(image, &gdal_message);
  if (!model)
    throw_input_error(image.string(), ": GDAL cannot open it as a raster",
                      gdal_message.empty() ? std::string() : " (" + gdal_message + ")");
  return std::move(*model);
}

}  // namespace diastereo::rpc
