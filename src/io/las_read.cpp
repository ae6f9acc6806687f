// LAS reader: the header and VLRs are parsed once (and checked against the file's size, so a
// truncated file is refused before any point is read), then point records are decoded chunk by
// chunk into a buffer the size of the chunk.

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "diastereo/core/error.hpp"
#include "diastereo/io/las.hpp"
#include "las_format.hpp"

namespace diastereo::io {
namespace fs = std::filesystem;

namespace {

// The byte offset of red in each point format, 0 for formats without colour.
constexpr std::size_t kRgbOffset[11] = {0, 0, 20, 28, 0, 28, 0, 30, 30, 0, 30};

std::string text_field(const char* at, std::size_t capacity) {
  return std::string(at, strnlen(at, capacity));
}

template <class T>
double load_as(const char* at) {
  return static_cast<double>(las::load<T>(at));
}

double load_extra(const char* at, LasExtraType type) {
  switch (type) {
    case LasExtraType::UInt8: return load_as<std::uint8_t>(at);
    case LasExtraType::Int8: return load_as<std::int8_t>(at);
    case LasExtraType::UInt16: return load_as<std::uint16_t>(at);
    case LasExtraType::Int16: return load_as<std::int16_t>(at);
    case LasExtraType::UInt32: return load_as<std::uint32_t>(at);
    case LasExtraType::Int32: return load_as<std::int32_t>(at);
    case LasExtraType::UInt64: return load_as<std::uint64_t>(at);
    case LasExtraType::Int64: return load_as<std::int64_t>(at);
    case LasExtraType::Float32: return load_as<float>(at);
    case LasExtraType::Float64: return load_as<double>(at);
  }
  return 0;
}

// ProjectedCSTypeGeoKey (3072) or else GeographicTypeGeoKey (2048) of a GeoKeyDirectoryTag
// (LAS 1.0 to 1.3 files); 0 when neither is an EPSG code stored in the directory itself.
int epsg_of_geokeys(const std::string& payload) {
  const std::size_t shorts = payload.size() / 2;
  if (shorts < 4) return 0;
  auto at = [&](std::size_t i) { return las::load<std::uint16_t>(payload.data() + 2 * i); };
  const std::size_t keys = std::min<std::size_t>(at(3), (shorts - 4) / 4);
  int geographic = 0;
  for (std::size_t k = 0; k < keys; ++k) {
    const std::size_t e = 4 + 4 * k;
    if (at(e + 1) != 0 || at(e + 2) != 1) continue;  // the value is elsewhere, not a code
    if (at(e) == 3072 && at(e + 3) > 0 && at(e + 3) < 32767) return at(e + 3);
    if (at(e) == 2048 && at(e + 3) > 0 && at(e + 3) < 32767) geographic = at(e + 3);
  }
  return geographic;
}

}  // namespace

LasReader::LasReader(const fs::path& path) : path_(path), in_(path, std::ios::binary) {
  if (!in_) throw_input_error(path_.string(), ": cannot open the LAS file: ", std::strerror(errno));
  parse_header();
}

void LasReader::parse_header() {
  const std::string where = path_.string() + ": ";
  std::error_code ec;
  const std::uintmax_t file_size = fs::file_size(path_, ec);
  char h[las::kHeaderSize14] = {};
  in_.read(h, las::kHeaderSize12);
  if (in_.gcount() < 4 || std::memcmp(h, "LASF", 4) != 0)
    throw_input_error(where, "not a LAS file (expected the signature \"LASF\" at byte 0)");
  if (!in_)
    throw_input_error(where, "truncated LAS header (", in_.gcount(), " bytes, expected at least ",
                      las::kHeaderSize12, ")");
  const int major = h[las::kVersionMajor], minor = h[las::kVersionMinor];
  if (major != 1 || minor < 0 || minor > 4)
    throw_input_error(where, "LAS version ", major, ".", minor, " is not supported (1.0 to 1.4)");
  const std::uint16_t header_size = las::load<std::uint16_t>(h + las::kHeaderSizeField);
  const std::size_t needed = minor >= 4 ? las::kHeaderSize14 : las::kHeaderSize12;
  if (header_size < needed)
    throw_input_error(where, "LAS ", major, ".", minor, " header size is ", header_size,
                      " bytes, expected at least ", needed);
  if (minor >= 4) {
    in_.read(h + las::kHeaderSize12, las::kHeaderSize14 - las::kHeaderSize12);
    if (!in_) throw_input_error(where, "truncated LAS 1.4 header (expected 375 bytes)");
  }
  const int format_byte = static_cast<std::uint8_t>(h[las::kPointFormat]);
  if (format_byte & 0xC0)
    throw_input_error(where,
                      "compressed LAS (LAZ) is not supported (LASzip is not packaged in Debian "
                      "12); decompress it first, e.g. with `pdal translate` or `laszip`");
  point_format_ = format_byte;
  if (point_format_ > 10)
    throw_input_error(where, "point data record format ", point_format_,
                      " is not supported (expected 0 to 10)");
  record_length_ = las::load<std::uint16_t>(h + las::kRecordLength);
  if (record_length_ < las::kBaseRecordSize[point_format_])
    throw_input_error(where, "point records of ", record_length_, " bytes are shorter than format ",
                      point_format_, "'s ", las::kBaseRecordSize[point_format_]);
  rgb_offset_ = kRgbOffset[point_format_];
  extra_offset_ = las::kBaseRecordSize[point_format_];
  data_offset_ = las::load<std::uint32_t>(h + las::kPointDataOffset);
  count_ = las::load<std::uint32_t>(h + las::kLegacyPointCount);
  if (minor >= 4 && las::load<std::uint64_t>(h + las::kPointCount) > 0)
    count_ = las::load<std::uint64_t>(h + las::kPointCount);
  for (int c = 0; c < 3; ++c) {
    scale_[c] = las::load<double>(h + las::kScale + 8 * c);
    offset_[c] = las::load<double>(h + las::kOffset + 8 * c);
    max_[c] = las::load<double>(h + las::kMaxX + 16 * c);
    min_[c] = las::load<double>(h + las::kMaxX + 16 * c + 8);
    if (!(scale_[c] > 0) && !(scale_[c] < 0))
      throw_input_error(where, "LAS scale factor ", c, " is ", scale_[c], " (expected non-zero)");
  }
  if (data_offset_ < header_size || data_offset_ > file_size)
    throw_input_error(where, "LAS point data offset ", data_offset_, " is outside the file (",
                      file_size, " bytes, header ", header_size, ")");
  if (ec || count_ > (file_size - data_offset_) / record_length_)
    throw_input_error(where, "truncated LAS file: ", count_, " points of ", record_length_,
                      " bytes need ", data_offset_ + count_ * record_length_,
                      " bytes, the file has ", file_size);
  parse_vlrs(las::load<std::uint32_t>(h + las::kVlrCount), header_size);
  if (minor >= 4) {
    const std::uint64_t evlr_start = las::load<std::uint64_t>(h + las::kEvlrStart);
    const std::uint32_t evlr_count = las::load<std::uint32_t>(h + las::kEvlrCount);
    std::uint64_t at = evlr_start;
    for (std::uint32_t i = 0; i < evlr_count && evlr_start > 0; ++i) {
      char e[las::kEvlrHeaderSize];
      in_.seekg(static_cast<std::streamoff>(at));
      in_.read(e, sizeof e);
      if (!in_) throw_input_error(where, "truncated LAS extended VLR ", i, " at byte ", at);
      const std::uint64_t length = las::load<std::uint64_t>(e + 20);
      if (length > file_size - at - sizeof e)
        throw_input_error(where, "LAS extended VLR ", i, " runs past the end of the file");
      if (text_field(e + 2, 16) == las::kProjectionUser &&
          las::load<std::uint16_t>(e + 18) == las::kWktRecord) {
        std::string payload(length, '\0');
        in_.read(payload.data(), static_cast<std::streamsize>(length));
        wkt_ = text_field(payload.data(), payload.size());
      }
      at += sizeof e + length;
    }
  }
  if (!wkt_.empty()) epsg_ = epsg_of_wkt(wkt_);
  in_.clear();
  in_.seekg(static_cast<std::streamoff>(data_offset_));
}

void LasReader::parse_vlrs(std::uint32_t count, std::uint32_t header_size) {
  const std::string where = path_.string() + ": ";
  std::uint64_t at = header_size;
  in_.seekg(at);
  for (std::uint32_t i = 0; i < count; ++i) {
    char v[las::kVlrHeaderSize];
    in_.read(v, sizeof v);
    const std::uint16_t length = las::load<std::uint16_t>(v + 20);
    if (!in_ || at + sizeof v + length > data_offset_)
      throw_input_error(where, "LAS VLR ", i, " of ", count, " runs past the point data (byte ",
                        data_offset_, ")");
    std::string payload(length, '\0');
    in_.read(payload.data(), length);
    const std::string user = text_field(v + 2, 16);
    const std::uint16_t record = las::load<std::uint16_t>(v + 18);
    if (user == las::kProjectionUser && record == las::kWktRecord)
      wkt_ = text_field(payload.data(), payload.size());
    else if (user == las::kProjectionUser && record == las::kGeoKeysRecord)
      epsg_ = epsg_of_geokeys(payload);
    else if (user == las::kSpecUser && record == las::kExtraBytesRecord)
      parse_extra_bytes(payload);
    at += sizeof v + length;
  }
}

void LasReader::parse_extra_bytes(const std::string& payload) {
  const std::string where = path_.string() + ": LAS Extra Bytes VLR: ";
  if (payload.size() % las::kExtraBytesEntrySize != 0)
    throw_input_error(where, payload.size(), " bytes, expected a multiple of ",
                      las::kExtraBytesEntrySize);
  std::size_t at = extra_offset_;
  for (std::size_t k = 0; k < payload.size() / las::kExtraBytesEntrySize; ++k) {
    const char* entry = payload.data() + k * las::kExtraBytesEntrySize;
    const int type = static_cast<std::uint8_t>(entry[2]);
    // Type 0: "undocumented" bytes, as many as the options field says; skipped.
    const std::size_t size = type == 0
                                 ? static_cast<std::uint8_t>(entry[3])
                                 : (type <= 10 ? size_of(static_cast<LasExtraType>(type)) : 0);
    if (size == 0)
      throw_input_error(where, "dimension ", k, " has data type ", type,
                        " (expected 0 to 10; arrays, types 11 to 30, are deprecated)");
    if (type != 0) {
      extras_.push_back({text_field(entry + las::kExtraBytesName, 32),
                         static_cast<LasExtraType>(type),
                         text_field(entry + las::kExtraBytesDescription, 32)});
      extra_offsets_.push_back(at);
    }
    at += size;
  }
  if (at > record_length_)
    throw_input_error(where, "the extra dimensions need records of ", at,
                      " bytes, the header says ", record_length_);
}

void LasReader::read_record(const char* r, LasPoints& chunk) const {
  for (int c = 0; c < 3; ++c)
    chunk.xyz.push_back(las::load<std::int32_t>(r + 4 * c) * scale_[c] + offset_[c]);
  chunk.intensity.push_back(las::load<std::uint16_t>(r + 12));
  chunk.point_source.push_back(las::load<std::uint16_t>(r + (point_format_ >= 6 ? 20 : 18)));
  if (rgb_offset_ > 0)
    for (int c = 0; c < 3; ++c)
      chunk.rgb.push_back(las::load<std::uint16_t>(r + rgb_offset_ + 2 * c));
  for (std::size_t k = 0; k < extras_.size(); ++k)
    chunk.extras[k].push_back(load_extra(r + extra_offsets_[k], extras_[k].type));
}

std::size_t LasReader::read(LasPoints& chunk, std::size_t max_points) {
  chunk.extras.resize(extras_.size());
  chunk.clear();
  const std::size_t n =
      static_cast<std::size_t>(std::min<std::uint64_t>(max_points, count_ - done_));
  if (n == 0) return 0;
  buffer_.resize(n * record_length_);
  in_.read(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  if (!in_)
    throw_input_error(path_.string(), ": truncated LAS file: point ",
                      done_ + in_.gcount() / record_length_, " of ", count_, " is missing");
  chunk.xyz.reserve(3 * n);
  for (std::size_t i = 0; i < n; ++i) read_record(buffer_.data() + i * record_length_, chunk);
  done_ += n;
  return n;
}

LasPoints read_las(const fs::path& path) {
  LasReader reader(path);
  LasPoints all, chunk;
  all.extras.resize(reader.extras().size());
  while (reader.read(chunk, 1 << 16) > 0) {
    all.xyz.insert(all.xyz.end(), chunk.xyz.begin(), chunk.xyz.end());
    all.intensity.insert(all.intensity.end(), chunk.intensity.begin(), chunk.intensity.end());
    all.rgb.insert(all.rgb.end(), chunk.rgb.begin(), chunk.rgb.end());
    all.point_source.insert(all.point_source.end(), chunk.point_source.begin(),
                            chunk.point_source.end());
    for (std::size_t k = 0; k < all.extras.size(); ++k)
      all.extras[k].insert(all.extras[k].end(), chunk.extras[k].begin(), chunk.extras[k].end());
  }
  return all;
}

}  // namespace diastereo::io
