// PLY writer: one fixed layout (binary little-endian, double xyz, uchar rgb, float extras), so
// every cloud we write reads back bit-identical and other tools (plyfile, CloudCompare, PDAL)
// open it.

#include <bit>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <set>

#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/ply.hpp"

namespace diastereo::io {
namespace fs = std::filesystem;

namespace {

bool has_blank(const std::string& text) {
  return text.find_first_of(" \t\r\n\v\f") != std::string::npos;
}

void check_cloud(const fs::path& path, const PlyCloud& cloud) {
  const std::size_t n = cloud.size();
  const std::string where = path.string() + ": cannot write the point cloud: ";
  if (cloud.xyz.size() % 3 != 0)
    throw_usage_error(where, "xyz has ", cloud.xyz.size(), " values, expected a multiple of 3");
  if (!cloud.rgb.empty() && cloud.rgb.size() != 3 * n)
    throw_usage_error(where, "rgb has ", cloud.rgb.size(), " values, expected 0 or ", 3 * n);
  if (cloud.epsg < 0) throw_usage_error(where, "EPSG code ", cloud.epsg, " is negative");
  if (cloud.extras.size() != cloud.extra_names.size())
    throw_usage_error(where, cloud.extra_names.size(), " extra names but ", cloud.extras.size(),
                      " extra columns");
  std::set<std::string> names{"x", "y", "z", "red", "green", "blue"};
  for (std::size_t k = 0; k < cloud.extras.size(); ++k) {
    const std::string& name = cloud.extra_names[k];
    if (name.empty() || has_blank(name))
      throw_usage_error(where, "extra column name \"", name, "\" is empty or has blanks");
    if (!names.insert(name).second)
      throw_usage_error(where, "extra column name \"", name, "\" is used twice or is reserved");
    if (cloud.extras[k].size() != n)
      throw_usage_error(where, "extra column \"", name, "\" has ", cloud.extras[k].size(),
                        " values, expected ", n);
  }
  for (const std::string& comment : cloud.comments)
    if (comment.find_first_of("\r\n") != std::string::npos)
      throw_usage_error(where, "header comment \"", comment, "\" has a line break");
}

std::string header_for(const PlyCloud& cloud) {
  std::string header = "ply\nformat binary_little_endian 1.0\n";
  if (cloud.epsg > 0) header += "comment crs EPSG:" + std::to_string(cloud.epsg) + "\n";
  for (const std::string& comment : cloud.comments) header += "comment " + comment + "\n";
  header += "element vertex " + std::to_string(cloud.size()) + "\n";
  header += "property double x\nproperty double y\nproperty double z\n";
  if (!cloud.rgb.empty())
    header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  for (const std::string& name : cloud.extra_names) header += "property float " + name + "\n";
  return header + "end_header\n";
}

template <class T>
char* put_little_endian(char* out, T value) {
  static_assert(std::endian::native == std::endian::little ||
                std::endian::native == std::endian::big);
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  std::memcpy(out, bytes, sizeof(T));
  return out + sizeof(T);
}

// Records are assembled in a bounded buffer, so writing costs no copy of the whole cloud.
void write_records(std::ofstream& out, const PlyCloud& cloud) {
  const std::size_t n = cloud.size();
  const bool rgb = !cloud.rgb.empty();
  const std::size_t stride = 24 + (rgb ? 3 : 0) + 4 * cloud.extras.size();
  constexpr std::size_t kChunk = 1 << 16;
  std::vector<char> buffer(kChunk * stride);
  for (std::size_t first = 0; first < n; first += kChunk) {
    const std::size_t last = std::min(n, first + kChunk);
    char* at = buffer.data();
    for (std::size_t i = first; i < last; ++i) {
      for (int c = 0; c < 3; ++c) at = put_little_endian(at, cloud.xyz[3 * i + c]);
      if (rgb)
        for (int c = 0; c < 3; ++c) *at++ = static_cast<char>(cloud.rgb[3 * i + c]);
      for (const std::vector<float>& column : cloud.extras) at = put_little_endian(at, column[i]);
    }
    out.write(buffer.data(), at - buffer.data());
  }
}

}  // namespace

void write_ply(const fs::path& path, const PlyCloud& cloud) {
  check_cloud(path, cloud);
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
    if (!out)
      throw_runtime_error("cannot create ", file.temp_path().string(), ": ", std::strerror(errno));
    const std::string header = header_for(cloud);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    write_records(out, cloud);
    out.flush();
    if (!out) throw_resource_error("cannot write ", path.string(), " (disk full?)");
  }
  file.commit();
}

}  // namespace diastereo::io
