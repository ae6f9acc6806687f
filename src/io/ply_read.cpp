// PLY reader: the header is parsed once, then vertex records are decoded chunk by chunk, so a
// cloud of any size is read in memory bounded by the chunk.

#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <limits>
#include <regex>
#include <sstream>

#include "diastereo/core/error.hpp"
#include "diastereo/io/ply.hpp"

namespace diastereo::io {
namespace fs = std::filesystem;
using Type = PlyReader::Type;

namespace {

constexpr std::size_t kMaxHeaderBytes = 1 << 20;

struct Element {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyReader::Property> properties;
  bool has_list = false;
  std::size_t stride = 0;
};

bool parse_type(const std::string& name, Type& type) {
  static const std::pair<const char*, Type> kNames[] = {
      {"char", Type::Int8},      {"int8", Type::Int8},       {"uchar", Type::UInt8},
      {"uint8", Type::UInt8},    {"short", Type::Int16},     {"int16", Type::Int16},
      {"ushort", Type::UInt16},  {"uint16", Type::UInt16},   {"int", Type::Int32},
      {"int32", Type::Int32},    {"uint", Type::UInt32},     {"uint32", Type::UInt32},
      {"float", Type::Float32},  {"float32", Type::Float32}, {"double", Type::Float64},
      {"float64", Type::Float64}};
  for (const auto& [text, value] : kNames)
    if (name == text) {
      type = value;
      return true;
    }
  return false;
}

std::size_t type_size(Type type) {
  switch (type) {
    case Type::Int8:
    case Type::UInt8: return 1;
    case Type::Int16:
    case Type::UInt16: return 2;
    case Type::Int32:
    case Type::UInt32:
    case Type::Float32: return 4;
    case Type::Float64: return 8;
  }
  return 0;
}

// "crs EPSG:32631" (ours) or "projection: CRS epsg:32631" (s2p, plyflatten); 0 otherwise.
int epsg_from_comment(const std::string& comment) {
  static const std::regex kCrs(R"(^\s*(projection:\s*)?crs\s+epsg:(\d{1,9})\s*$)",
                               std::regex::icase);
  std::smatch match;
  if (!std::regex_match(comment, match, kCrs)) return 0;
  return std::stoi(match[2].str());
}

template <class T>
T load(const char* at, bool swap) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, at, sizeof(T));
  if (swap)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

double decode(const char* record, const PlyReader::Property& property, bool swap) {
  const char* at = record + property.offset;
  switch (property.type) {
    case Type::Int8: return load<std::int8_t>(at, false);
    case Type::UInt8: return load<std::uint8_t>(at, false);
    case Type::Int16: return load<std::int16_t>(at, swap);
    case Type::UInt16: return load<std::uint16_t>(at, swap);
    case Type::Int32: return load<std::int32_t>(at, swap);
    case Type::UInt32: return load<std::uint32_t>(at, swap);
    case Type::Float32: return load<float>(at, swap);
    case Type::Float64: return load<double>(at, swap);
  }
  return 0;
}

std::string trimmed_line(std::string line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return line;
}

void prepare_chunk(PlyCloud& chunk, std::size_t n, bool rgb, std::size_t extras) {
  chunk.xyz.resize(3 * n);
  chunk.rgb.resize(rgb ? 3 * n : 0);
  chunk.extras.resize(extras);
  for (std::vector<float>& column : chunk.extras) column.resize(n);
}

}  // namespace

PlyReader::PlyReader(const fs::path& path) : path_(path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw_input_error(path.string(), ": file not found");
  if (fs::is_directory(path, ec)) throw_input_error(path.string(), ": is a folder, expected a PLY");
  in_.open(path, std::ios::binary);
  if (!in_) throw_input_error(path.string(), ": cannot open for reading: ", std::strerror(errno));
  parse_header();
}

void PlyReader::parse_header() {
  const std::string where = path_.string() + ": ";
  std::string line;
  std::size_t header_bytes = 0;
  auto next_line = [&]() -> bool {
    if (!std::getline(in_, line)) return false;
    header_bytes += line.size() + 1;
    if (header_bytes > kMaxHeaderBytes)
      throw_input_error(where, "PLY header longer than ", kMaxHeaderBytes,
                        " bytes (no end_header)");
    line = trimmed_line(line);
    return true;
  };
  if (!next_line() || line != "ply") throw_input_error(where, "not a PLY file (no \"ply\" line)");
  std::vector<Element> elements;
  bool have_format = false;
  bool ended = false;
  while (!ended && next_line()) {
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "comment") {
      std::string text = line.substr(std::min(line.size(), line.find("comment") + 8));
      if (const int code = epsg_from_comment(text); code > 0)
        epsg_ = code;
      else
        comments_.push_back(text);
    } else if (keyword == "obj_info" || keyword.empty()) {
    } else if (keyword == "format") {
      std::string format, version;
      words >> format >> version;
      if (format == "ascii")
        format_ = Format::Ascii;
      else if (format == "binary_little_endian")
        format_ = Format::BinaryLittleEndian;
      else if (format == "binary_big_endian")
        format_ = Format::BinaryBigEndian;
      else
        throw_input_error(where, "unknown PLY format \"", format,
                          "\"; expected ascii, binary_little_endian or binary_big_endian");
      if (version != "1.0") throw_input_error(where, "unsupported PLY version \"", version, "\"");
      have_format = true;
    } else if (keyword == "element") {
      Element element;
      long long count = -1;
      if (!(words >> element.name >> count) || count < 0)
        throw_input_error(where, "bad PLY header line \"", line, "\"");
      element.count = static_cast<std::size_t>(count);
      elements.push_back(element);
    } else if (keyword == "property") {
      if (elements.empty()) throw_input_error(where, "PLY property before any element");
      Element& element = elements.back();
      std::string type_name, name;
      words >> type_name;
      if (type_name == "list") {
        element.has_list = true;
        continue;
      }
      Property property;
      if (!(words >> name) || !parse_type(type_name, property.type))
        throw_input_error(where, "bad PLY property line \"", line, "\"");
      property.name = name;
      property.offset = element.stride;
      element.stride += type_size(property.type);
      element.properties.push_back(property);
    } else if (keyword == "end_header") {
      ended = true;
    } else {
      throw_input_error(where, "unknown PLY header keyword \"", keyword, "\"");
    }
  }
  if (!ended) throw_input_error(where, "PLY header has no end_header line (truncated?)");
  if (!have_format) throw_input_error(where, "PLY header has no format line");

  std::size_t vertex = elements.size();
  for (std::size_t i = 0; i < elements.size(); ++i)
    if (elements[i].name == "vertex") vertex = i;
  if (vertex == elements.size()) throw_input_error(where, "PLY has no \"vertex\" element");
  const Element& vertices = elements[vertex];
  if (vertices.has_list)
    throw_input_error(where, "PLY vertex element has list properties, which are not supported");
  properties_ = vertices.properties;
  count_ = vertices.count;
  stride_ = vertices.stride;

  const char* kXyz[] = {"x", "y", "z"};
  const char* kRgb[] = {"red", "green", "blue"};
  for (int c = 0; c < 3; ++c)
    for (std::size_t p = 0; p < properties_.size(); ++p) {
      if (properties_[p].name == kXyz[c]) xyz_[c] = static_cast<int>(p);
      if (properties_[p].name == kRgb[c] && properties_[p].type == Type::UInt8)
        rgb_[c] = static_cast<int>(p);
    }
  for (int c = 0; c < 3; ++c)
    if (xyz_[c] < 0) throw_input_error(where, "PLY vertex element has no property ", kXyz[c]);
  if (rgb_[0] < 0 || rgb_[1] < 0 || rgb_[2] < 0) rgb_[0] = rgb_[1] = rgb_[2] = -1;
  for (std::size_t p = 0; p < properties_.size(); ++p) {
    const int index = static_cast<int>(p);
    if (index == xyz_[0] || index == xyz_[1] || index == xyz_[2]) continue;
    if (has_rgb() && (index == rgb_[0] || index == rgb_[1] || index == rgb_[2])) continue;
    extra_columns_.push_back(index);
    extra_names_.push_back(properties_[p].name);
  }

  std::size_t skipped_bytes = 0;
  std::size_t skipped_lines = 0;
  for (std::size_t i = 0; i < vertex; ++i) {
    if (format_ != Format::Ascii && elements[i].has_list)
      throw_input_error(where, "PLY element \"", elements[i].name,
                        "\" before the vertices has list properties, which are not supported");
    skipped_bytes += elements[i].count * elements[i].stride;
    skipped_lines += elements[i].count;
  }
  if (format_ == Format::Ascii) {
    for (std::size_t i = 0; i < skipped_lines; ++i)
      if (!std::getline(in_, line)) throw_input_error(where, "PLY file is truncated");
    return;
  }
  skip_to_vertex_data(header_bytes + skipped_bytes);
}

void PlyReader::skip_to_vertex_data(std::size_t data_offset) {
  std::error_code ec;
  const std::uintmax_t file_size = fs::file_size(path_, ec);
  if (ec) throw_input_error(path_.string(), ": cannot get the file size: ", ec.message());
  const bool too_many = stride_ > 0 && count_ > std::numeric_limits<std::size_t>::max() / stride_;
  if (too_many || file_size < data_offset + count_ * stride_)
    throw_input_error(path_.string(), ": PLY file is truncated: the header announces ", count_,
                      " vertices of ", stride_, " bytes after ", data_offset,
                      " header bytes, but the file has ", file_size, " bytes");
  in_.seekg(static_cast<std::streamoff>(data_offset));
}

std::size_t PlyReader::read(PlyCloud& chunk, std::size_t max_points) {
  chunk.epsg = epsg_;
  chunk.extra_names = extra_names_;
  chunk.comments = comments_;
  const std::size_t n = std::min(max_points, count_ - done_);
  prepare_chunk(chunk, n, has_rgb(), extra_columns_.size());
  if (n == 0) return 0;
  if (format_ == Format::Ascii)
    read_ascii(chunk, done_, n);
  else
    read_binary(chunk, done_, n);
  done_ += n;
  return n;
}

void PlyReader::read_binary(PlyCloud& chunk, std::size_t first, std::size_t n) {
  buffer_.resize(n * stride_);
  in_.read(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  if (static_cast<std::size_t>(in_.gcount()) != buffer_.size())
    throw_input_error(path_.string(), ": PLY file is truncated at vertex ", first);
  const bool swap =
      (format_ == Format::BinaryBigEndian) != (std::endian::native == std::endian::big);
  for (std::size_t i = 0; i < n; ++i) {
    const char* record = buffer_.data() + i * stride_;
    for (int c = 0; c < 3; ++c) chunk.xyz[3 * i + c] = decode(record, properties_[xyz_[c]], swap);
    if (has_rgb())
      for (int c = 0; c < 3; ++c)
        chunk.rgb[3 * i + c] = static_cast<std::uint8_t>(record[properties_[rgb_[c]].offset]);
    for (std::size_t k = 0; k < extra_columns_.size(); ++k)
      chunk.extras[k][i] = static_cast<float>(decode(record, properties_[extra_columns_[k]], swap));
  }
}

void PlyReader::read_ascii(PlyCloud& chunk, std::size_t first, std::size_t n) {
  std::string line;
  std::vector<double> values(properties_.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::getline(in_, line))
      throw_input_error(path_.string(), ": PLY file is truncated at vertex ", first + i);
    const char* at = line.data();
    const char* end = line.data() + line.size();
    for (std::size_t p = 0; p < values.size(); ++p) {
      while (at < end && (*at == ' ' || *at == '\t')) ++at;
      const auto [next, error] = std::from_chars(at, end, values[p]);
      if (error != std::errc())
        throw_input_error(path_.string(), ": PLY vertex ", first + i, ": cannot read property ",
                          properties_[p].name, " as a number");
      at = next;
    }
    for (int c = 0; c < 3; ++c) chunk.xyz[3 * i + c] = values[xyz_[c]];
    if (has_rgb())
      for (int c = 0; c < 3; ++c)
        chunk.rgb[3 * i + c] = static_cast<std::uint8_t>(std::clamp(values[rgb_[c]], 0.0, 255.0));
    for (std::size_t k = 0; k < extra_columns_.size(); ++k)
      chunk.extras[k][i] = static_cast<float>(values[extra_columns_[k]]);
  }
}

PlyCloud read_ply(const fs::path& path) {
  PlyReader reader(path);
  PlyCloud cloud;
  reader.read(cloud, reader.count());
  return cloud;
}

}  // namespace diastereo::io
