// LAS 1.4 writer: one fixed layout (point format 7, 1 mm steps, WKT and Extra Bytes VLRs), the
// points encoded chunk by chunk into a buffer the size of the chunk, and the header rewritten
// at close with what only the whole cloud knows (counts and bounds).

#include <cpl_conv.h>
#include <ogr_srs_api.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>

#include "diastereo/core/error.hpp"
#include "diastereo/io/las.hpp"
#include "gdal_support.hpp"
#include "las_format.hpp"

namespace diastereo::io {
namespace fs = std::filesystem;

namespace {

constexpr double kScale = 0.001;          // 1 mm
constexpr std::size_t kPointFormat = 7;   // XYZ, intensity, RGB, GPS time (unused)
constexpr double kOffsetStepXy = 1000.0;  // offsets are whole kilometres: readable, stable

struct SrsRelease {
  void operator()(OGRSpatialReferenceH srs) const {
    if (srs) OSRRelease(srs);
  }
};
using SrsHandle = std::unique_ptr<std::remove_pointer_t<OGRSpatialReferenceH>, SrsRelease>;

void put_text(char* out, std::size_t capacity, const std::string& text) {
  std::memcpy(out, text.data(), std::min(text.size(), capacity - 1));  // NUL-terminated
}

void check_field_text(const fs::path& path, const std::string& what, const std::string& text) {
  if (text.size() > 31)
    throw_usage_error(path.string(), ": cannot write the LAS file: ", what, " \"", text,
                      "\" is longer than 31 characters");
}

void check_layout(const fs::path& path, const LasLayout& layout) {
  const std::string where = path.string() + ": cannot write the LAS file: ";
  if (layout.epsg <= 0) throw_usage_error(where, "EPSG code ", layout.epsg, " is not positive");
  if (!layout.offset.empty() && layout.offset.size() != 3)
    throw_usage_error(where, "the offset has ", layout.offset.size(), " values, expected 0 or 3");
  check_field_text(path, "system identifier", layout.system_identifier);
  check_field_text(path, "generating software", layout.generating_software);
  std::set<std::string> names;
  for (const LasExtraDimension& extra : layout.extras) {
    if (extra.name.empty())
      throw_usage_error(where, "an extra dimension has no name (expected 1 to 31 characters)");
    check_field_text(path, "extra dimension name", extra.name);
    check_field_text(path, "extra dimension description", extra.description);
    if (!names.insert(extra.name).second)
      throw_usage_error(where, "extra dimension \"", extra.name, "\" is declared twice");
    if (size_of(extra.type) == 0)
      throw_usage_error(where, "extra dimension \"", extra.name, "\" has no known data type");
  }
}

void check_chunk(const fs::path& path, const LasLayout& layout, const LasPoints& chunk) {
  const std::size_t n = chunk.size();
  const std::string where = path.string() + ": cannot write the LAS points: ";
  if (chunk.xyz.size() % 3 != 0)
    throw_usage_error(where, "xyz has ", chunk.xyz.size(), " values, expected a multiple of 3");
  if (!chunk.intensity.empty() && chunk.intensity.size() != n)
    throw_usage_error(where, "intensity has ", chunk.intensity.size(), " values, expected 0 or ",
                      n);
  if (!chunk.rgb.empty() && chunk.rgb.size() != 3 * n)
    throw_usage_error(where, "rgb has ", chunk.rgb.size(), " values, expected 0 or ", 3 * n);
  if (!chunk.point_source.empty() && chunk.point_source.size() != n)
    throw_usage_error(where, "point_source has ", chunk.point_source.size(),
                      " values, expected 0 or ", n);
  if (chunk.extras.size() != layout.extras.size())
    throw_usage_error(where, chunk.extras.size(), " extra columns, but the layout declares ",
                      layout.extras.size());
  for (std::size_t k = 0; k < chunk.extras.size(); ++k)
    if (chunk.extras[k].size() != n)
      throw_usage_error(where, "extra column \"", layout.extras[k].name, "\" has ",
                        chunk.extras[k].size(), " values, expected ", n);
  for (double v : chunk.xyz)
    if (!std::isfinite(v)) throw_usage_error(where, "a coordinate is ", v, " (expected finite)");
}

// The spec's Extra Bytes descriptor (table 24): type, name, description; no no-data, min, max,
// scale or offset (options 0), so a reader takes the stored value as is.
std::string extra_bytes_payload(const std::vector<LasExtraDimension>& extras) {
  std::string payload(extras.size() * las::kExtraBytesEntrySize, '\0');
  for (std::size_t k = 0; k < extras.size(); ++k) {
    char* entry = payload.data() + k * las::kExtraBytesEntrySize;
    entry[2] = static_cast<char>(extras[k].type);
    put_text(entry + las::kExtraBytesName, 32, extras[k].name);
    put_text(entry + las::kExtraBytesDescription, 32, extras[k].description);
  }
  return payload;
}

std::string vlr(const char* user, std::uint16_t record, const std::string& description,
                const std::string& payload) {
  std::string bytes(las::kVlrHeaderSize, '\0');
  put_text(bytes.data() + 2, 17, user);  // user id: 16 characters, NUL-padded (not terminated)
  las::store<std::uint16_t>(bytes.data() + 18, record);
  las::store<std::uint16_t>(bytes.data() + 20, static_cast<std::uint16_t>(payload.size()));
  put_text(bytes.data() + 22, 32, description);
  return bytes + payload;
}

template <class T>
void store_as(char* out, double value) {
  las::store<T>(out, static_cast<T>(value));
}

void store_extra(char* out, LasExtraType type, double value) {
  switch (type) {
    case LasExtraType::UInt8: return store_as<std::uint8_t>(out, value);
    case LasExtraType::Int8: return store_as<std::int8_t>(out, value);
    case LasExtraType::UInt16: return store_as<std::uint16_t>(out, value);
    case LasExtraType::Int16: return store_as<std::int16_t>(out, value);
    case LasExtraType::UInt32: return store_as<std::uint32_t>(out, value);
    case LasExtraType::Int32: return store_as<std::int32_t>(out, value);
    case LasExtraType::UInt64: return store_as<std::uint64_t>(out, value);
    case LasExtraType::Int64: return store_as<std::int64_t>(out, value);
    case LasExtraType::Float32: return store_as<float>(out, value);
    case LasExtraType::Float64: return store_as<double>(out, value);
  }
}

}  // namespace

const NameTable<CloudFormat>& cloud_format_names() {
  static const NameTable<CloudFormat> names("point cloud format",
                                            {{CloudFormat::Ply, "ply"}, {CloudFormat::Las, "las"}});
  return names;
}

std::string extension_of(CloudFormat format) {
  return format == CloudFormat::Las ? ".las" : ".ply";
}

std::size_t size_of(LasExtraType type) {
  switch (type) {
    case LasExtraType::UInt8:
    case LasExtraType::Int8: return 1;
    case LasExtraType::UInt16:
    case LasExtraType::Int16: return 2;
    case LasExtraType::UInt32:
    case LasExtraType::Int32:
    case LasExtraType::Float32: return 4;
    case LasExtraType::UInt64:
    case LasExtraType::Int64:
    case LasExtraType::Float64: return 8;
  }
  return 0;
}

void LasPoints::clear() {
  xyz.clear();
  intensity.clear();
  rgb.clear();
  point_source.clear();
  for (std::vector<double>& column : extras) column.clear();
}

std::string wkt_of_epsg(int epsg) {
  detail::GdalErrorCapture errors;
  SrsHandle srs(OSRNewSpatialReference(nullptr));
  if (epsg <= 0 || OSRImportFromEPSG(srs.get(), epsg) != OGRERR_NONE)
    throw_usage_error("EPSG:", epsg, " is not a coordinate reference system GDAL knows",
                      errors.suffix());
  char* wkt = nullptr;
  std::string result;
  if (OSRExportToWkt(srs.get(), &wkt) == OGRERR_NONE && wkt) result = wkt;
  CPLFree(wkt);
  if (result.empty()) throw_usage_error("EPSG:", epsg, " has no WKT", errors.suffix());
  return result;
}

int epsg_of_wkt(const std::string& wkt) {
  detail::GdalErrorCapture errors;
  SrsHandle srs(OSRNewSpatialReference(nullptr));
  // WKT only: OSRSetFromUserInput would also open a file or a URL a damaged file names.
  std::string text = wkt;
  char* at = text.data();
  if (wkt.empty() || OSRImportFromWkt(srs.get(), &at) != OGRERR_NONE) return 0;
  const char* authority = OSRGetAuthorityName(srs.get(), nullptr);
  if (!authority) OSRAutoIdentifyEPSG(srs.get());
  authority = OSRGetAuthorityName(srs.get(), nullptr);
  const char* code = OSRGetAuthorityCode(srs.get(), nullptr);
  if (!authority || !code || !EQUAL(authority, "EPSG")) return 0;
  return std::atoi(code);
}

LasWriter::LasWriter(const fs::path& path, LasLayout layout)
    : path_(path), layout_(std::move(layout)) {
  check_layout(path_, layout_);
  record_length_ = las::kBaseRecordSize[kPointFormat];
  for (const LasExtraDimension& extra : layout_.extras) record_length_ += size_of(extra.type);
  if (layout_.offset.size() == 3) {
    std::copy(layout_.offset.begin(), layout_.offset.end(), offset_.begin());
    offset_chosen_ = true;
  }
  const std::string wkt = wkt_of_epsg(layout_.epsg);  // before any file exists
  file_ = std::make_unique<AtomicFile>(path_);
  out_.open(file_->temp_path(), std::ios::binary | std::ios::trunc);
  if (!out_)
    throw_runtime_error("cannot create ", file_->temp_path().string(), ": ", std::strerror(errno));
  write_preamble();
}

LasWriter::~LasWriter() = default;

// The header as it stands (counts and bounds so far), the WKT VLR and the Extra Bytes VLR. Their
// sizes do not depend on the points, so close() rewrites the header in place.
void LasWriter::write_preamble() {
  std::string vlrs = vlr(las::kProjectionUser, las::kWktRecord, "OGC WKT coordinate system",
                         wkt_of_epsg(layout_.epsg) + '\0');
  if (!layout_.extras.empty())
    vlrs += vlr(las::kSpecUser, las::kExtraBytesRecord, "extra bytes",
                extra_bytes_payload(layout_.extras));
  std::string header(las::kHeaderSize14, '\0');
  char* h = header.data();
  std::memcpy(h + las::kSignature, "LASF", 4);
  las::store<std::uint16_t>(h + las::kGlobalEncoding, las::kWktEncoding);
  h[las::kVersionMajor] = 1;
  h[las::kVersionMinor] = 4;
  put_text(h + las::kSystemIdentifier, 32, layout_.system_identifier);
  put_text(h + las::kGeneratingSoftware, 32, layout_.generating_software);
  // File creation day and year stay 0 (the spec's "unknown"): the same inputs give the same
  // bytes, whatever the day.
  las::store<std::uint16_t>(h + las::kHeaderSizeField, las::kHeaderSize14);
  las::store<std::uint32_t>(h + las::kPointDataOffset,
                            static_cast<std::uint32_t>(las::kHeaderSize14 + vlrs.size()));
  las::store<std::uint32_t>(h + las::kVlrCount, layout_.extras.empty() ? 1 : 2);
  h[las::kPointFormat] = static_cast<char>(kPointFormat);
  las::store<std::uint16_t>(h + las::kRecordLength, static_cast<std::uint16_t>(record_length_));
  // The legacy 32-bit counts stay 0: point formats 6 to 10 must not use them.
  for (int c = 0; c < 3; ++c) {
    las::store<double>(h + las::kScale + 8 * c, kScale);
    las::store<double>(h + las::kOffset + 8 * c, offset_[c]);
    las::store<double>(h + las::kMaxX + 16 * c, count_ ? max_[c] : 0.0);
    las::store<double>(h + las::kMaxX + 16 * c + 8, count_ ? min_[c] : 0.0);
  }
  las::store<std::uint64_t>(h + las::kPointCount, count_);
  // Every point is return 1 of 1 (one surface per pixel): all of them in the first slot.
  las::store<std::uint64_t>(h + las::kPointsByReturn, count_);
  out_.seekp(0);
  out_.write(header.data(), static_cast<std::streamsize>(header.size()));
  if (count_ == 0) out_.write(vlrs.data(), static_cast<std::streamsize>(vlrs.size()));
}

void LasWriter::choose_offset(const LasPoints& chunk) {
  if (offset_chosen_ || chunk.size() == 0) return;
  for (int c = 0; c < 2; ++c) {
    double low = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < chunk.size(); ++i) low = std::min(low, chunk.xyz[3 * i + c]);
    offset_[c] = std::floor(low / kOffsetStepXy) * kOffsetStepXy;
  }
  offset_[2] = 0;  // heights fit int32 at 1 mm from 0 (±2147 km)
  offset_chosen_ = true;
}

void LasWriter::encode(const LasPoints& chunk) {
  const std::size_t n = chunk.size();
  buffer_.assign(n * record_length_, '\0');
  for (std::size_t i = 0; i < n; ++i) {
    char* r = buffer_.data() + i * record_length_;
    for (int c = 0; c < 3; ++c) {
      const double steps = std::round((chunk.xyz[3 * i + c] - offset_[c]) / kScale);
      if (!(std::abs(steps) <= std::numeric_limits<std::int32_t>::max()))
        throw_usage_error(path_.string(), ": cannot write the LAS points: coordinate ",
                          chunk.xyz[3 * i + c], " is farther than 2147 km from the offset ",
                          offset_[c], " (int32 at 1 mm)");
      las::store<std::int32_t>(r + 4 * c, static_cast<std::int32_t>(steps));
      // The bounds of the stored coordinates, so that a reader's own bounds equal the header's.
      const double stored = steps * kScale + offset_[c];
      min_[c] = count_ + i == 0 ? stored : std::min(min_[c], stored);
      max_[c] = count_ + i == 0 ? stored : std::max(max_[c], stored);
    }
    if (!chunk.intensity.empty()) las::store<std::uint16_t>(r + 12, chunk.intensity[i]);
    r[14] = 0x11;  // return 1 of 1
    // Classification 0, "created, never classified": no classifier has looked at these points,
    // which is what 0 says (1, "unclassified", is for points a classifier left unassigned).
    r[16] = 0;
    if (!chunk.point_source.empty()) las::store<std::uint16_t>(r + 20, chunk.point_source[i]);
    // GPS time (22..29) stays 0: a satellite pair has no per-point time.
    if (!chunk.rgb.empty())
      for (int c = 0; c < 3; ++c) las::store<std::uint16_t>(r + 30 + 2 * c, chunk.rgb[3 * i + c]);
    std::size_t at = las::kBaseRecordSize[kPointFormat];
    for (std::size_t k = 0; k < layout_.extras.size(); ++k) {
      store_extra(r + at, layout_.extras[k].type, chunk.extras[k][i]);
      at += size_of(layout_.extras[k].type);
    }
  }
}

void LasWriter::write(const LasPoints& chunk) {
  if (!file_) throw_usage_error(path_.string(), ": the LAS writer is already closed");
  check_chunk(path_, layout_, chunk);
  choose_offset(chunk);
  encode(chunk);
  out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  if (!out_) throw_resource_error("cannot write ", path_.string(), " (disk full?)");
  count_ += chunk.size();
}

void LasWriter::close() {
  if (!file_) throw_usage_error(path_.string(), ": the LAS writer is already closed");
  write_preamble();
  out_.flush();
  if (!out_) throw_resource_error("cannot write ", path_.string(), " (disk full?)");
  out_.close();
  file_->commit();
  file_.reset();
}

}  // namespace diastereo::io
