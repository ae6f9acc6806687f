#pragma once
// Point clouds as PLY files (docs/architecture.md §4): we write binary little-endian PLY with
// `double x, y, z`, optional `uchar red, green, blue` and `float` extras, and the header comment
// `crs EPSG:<code>`. The reader streams by chunks (memory bounded by the chunk, not the file) and
// also takes what other tools write: s2p's "projection: CRS epsg:XXXXX" comment, big-endian and
// ASCII PLY, any scalar property type, other elements before or after "vertex".

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace diastereo::io {

struct PlyCloud {
  int epsg = 0;                            // header comment "crs EPSG:<code>"; 0 = none
  std::vector<double> xyz;                 // n×3, interleaved x0 y0 z0 x1 ...
  std::vector<std::uint8_t> rgb;           // n×3 or empty
  std::vector<std::string> extra_names;    // float32 per-point columns, e.g. "confidence"
  std::vector<std::vector<float>> extras;  // extras[k].size() == n
  std::vector<std::string> comments;       // other header comments, written as is
  std::size_t size() const { return xyz.size() / 3; }
};

// Binary little-endian PLY: double x y z, optional uchar red green blue, float extras; written
// atomically (temp + rename). Throws Error(Usage) on inconsistent sizes, an extra name that is
// empty, has blanks, repeats or takes x/y/z/red/green/blue, or a comment with a line break.
void write_ply(const std::filesystem::path& path, const PlyCloud& cloud);

// Streaming reader: memory bounded by the chunk size, not the file.
class PlyReader {
 public:
  // Parses the header. Error(Input) naming the file for: not a PLY, unknown format, no "vertex"
  // element, missing x/y/z, list properties in the vertex element, truncated binary data.
  explicit PlyReader(const std::filesystem::path& path);

  // The EPSG code of "comment crs EPSG:<code>" (or s2p's "projection: CRS epsg:<code>"); 0 when
  // the header has neither.
  int epsg() const { return epsg_; }
  std::size_t count() const { return count_; }
  bool has_rgb() const { return rgb_[0] >= 0; }
  // Every scalar vertex property other than x, y, z (and red, green, blue when they are uchar),
  // in file order; read as float.
  const std::vector<std::string>& extra_names() const { return extra_names_; }
  // The header comments other than the CRS one, in order.
  const std::vector<std::string>& comments() const { return comments_; }
  const std::filesystem::path& path() const { return path_; }

  // Replaces `chunk`'s points with the next at most `max_points` points (epsg, extra_names and
  // comments are set too); returns how many, 0 at the end. Error(Input) when the file ends early
  // or an ASCII value does not parse.
  std::size_t read(PlyCloud& chunk, std::size_t max_points);

  enum class Format { Ascii, BinaryLittleEndian, BinaryBigEndian };
  enum class Type { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };
  struct Property {
    std::string name;
    Type type = Type::Float32;
    std::size_t offset = 0;  // bytes from the start of the record (binary)
  };

 private:
  void parse_header();
  void skip_to_vertex_data(std::size_t header_bytes);
  void read_binary(PlyCloud& chunk, std::size_t first, std::size_t n);
  void read_ascii(PlyCloud& chunk, std::size_t first, std::size_t n);

  std::filesystem::path path_;
  std::ifstream in_;
  Format format_ = Format::BinaryLittleEndian;
  int epsg_ = 0;
  std::size_t count_ = 0;
  std::size_t done_ = 0;
  std::size_t stride_ = 0;  // bytes per vertex record (binary)
  std::vector<Property> properties_;
  int xyz_[3] = {-1, -1, -1};  // indices into properties_
  int rgb_[3] = {-1, -1, -1};
  std::vector<int> extra_columns_;
  std::vector<std::string> extra_names_;
  std::vector<std::string> comments_;
  std::vector<char> buffer_;
};

// The whole file in memory (small clouds, tests); prefer PlyReader for large ones.
PlyCloud read_ply(const std::filesystem::path& path);

}  // namespace diastereo::io
