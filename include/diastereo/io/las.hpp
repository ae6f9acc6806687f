#pragma once
// Point clouds as LAS 1.4 files (docs/architecture.md §4; ASPRS LAS 1.4 R15). We write point
// data record format 7 (XYZ, intensity, RGB; GPS time unused), coordinates at 1 mm (scale
// 0.001), the CRS as an OGC WKT VLR and per-point extra dimensions (our epipolar error, the pair
// index) through the Extra Bytes VLR. Written streaming: points go to the file chunk by chunk
// through a bounded buffer, and the header's counts and bounds are rewritten at close, so memory
// does not grow with the cloud. LAZ (compressed LAS) is not supported: LASzip is not packaged in
// Debian 12.

#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "diastereo/core/names.hpp"
#include "diastereo/io/atomic_file.hpp"

namespace diastereo::io {

// The file format of a point cloud we write (triangulate --format, config point_cloud.format).
enum class CloudFormat { Ply, Las };
const NameTable<CloudFormat>& cloud_format_names();  // ply, las
// ".ply" or ".las".
std::string extension_of(CloudFormat format);

// The Extra Bytes data types we write and read (the spec's codes 1 to 10).
enum class LasExtraType : std::uint8_t {
  UInt8 = 1,
  Int8 = 2,
  UInt16 = 3,
  Int16 = 4,
  UInt32 = 5,
  Int32 = 6,
  UInt64 = 7,
  Int64 = 8,
  Float32 = 9,
  Float64 = 10,
};
std::size_t size_of(LasExtraType type);

struct LasExtraDimension {
  std::string name;  // at most 31 characters, e.g. "epipolar_error"
  LasExtraType type = LasExtraType::Float32;
  std::string description;  // at most 31 characters, e.g. "epipolar error (px)"
};

// A chunk of points: what the writer takes and the reader gives.
struct LasPoints {
  std::vector<double> xyz;                  // n×3, interleaved x0 y0 z0 x1 ...
  std::vector<std::uint16_t> intensity;     // n, or empty (0)
  std::vector<std::uint16_t> rgb;           // n×3, or empty (0)
  std::vector<std::uint16_t> point_source;  // n, or empty (0)
  std::vector<std::vector<double>> extras;  // one column of n per declared extra dimension
  std::size_t size() const { return xyz.size() / 3; }
  void clear();
};

struct LasLayout {
  int epsg = 0;  // required: its WKT goes into the file
  std::vector<LasExtraDimension> extras;
  // Offsets of the stored integers; empty: each axis' first-chunk minimum rounded down to a
  // multiple of 1 km (x, y) or 0 (z). With 1 mm steps, int32 reaches ±2147 km from them.
  std::vector<double> offset;
  std::string system_identifier = "diastereo";  // header fields, at most 31 characters
  std::string generating_software = "diastereo";
};

// Streaming LAS 1.4 writer. open (the constructor) → write(chunk)... → close(). The file is
// written under a temporary name and renamed onto `path` by close(); a writer destroyed without
// close() (an exception on the way) removes it, so no half-written cloud is ever left.
class LasWriter {
 public:
  // Error(Usage) for an EPSG code GDAL does not know, or an extra dimension whose name is empty,
  // too long or repeated; Error(Usage) naming the folder when it does not exist; Error(Runtime)
  // when the temporary cannot be created.
  LasWriter(const std::filesystem::path& path, LasLayout layout);
  ~LasWriter();
  LasWriter(const LasWriter&) = delete;
  LasWriter& operator=(const LasWriter&) = delete;

  // Appends the chunk. Error(Usage) on inconsistent column sizes, a non-finite coordinate, or a
  // point too far from the offset for int32 at 1 mm; Error(Resource) when the disk is full.
  void write(const LasPoints& chunk);
  // Rewrites the header (point counts, per-return counts, bounds) and renames the file.
  void close();

  std::uint64_t count() const { return count_; }
  const std::array<double, 3>& offset() const { return offset_; }
  // Bytes the writer holds for points (its record buffer): bounded by the largest chunk, not
  // the cloud.
  std::size_t buffer_bytes() const { return buffer_.capacity(); }

 private:
  void write_preamble();
  void choose_offset(const LasPoints& chunk);
  void encode(const LasPoints& chunk);

  std::filesystem::path path_;
  LasLayout layout_;
  std::unique_ptr<AtomicFile> file_;
  std::ofstream out_;  // after file_: closed before the temporary is removed
  std::array<double, 3> offset_{};
  bool offset_chosen_ = false;
  std::size_t record_length_ = 0;
  std::uint64_t count_ = 0;
  std::array<double, 3> min_{}, max_{};
  std::vector<char> buffer_;
};

// Streaming reader of LAS 1.0 to 1.4, point data record formats 0 to 10 (uncompressed): XYZ,
// intensity, RGB where the format has it, point source ID and the Extra Bytes dimensions.
class LasReader {
 public:
  // Error(Input) naming the file for: not a LAS file (signature), LAZ (compressed), an
  // unsupported version or point format, a header or VLR that runs past the end, a point
  // record shorter than its format, or a file shorter than its points.
  explicit LasReader(const std::filesystem::path& path);

  // The EPSG code of the WKT VLR (or of the GeoTIFF keys of older files); 0 when there is none
  // or GDAL cannot identify one.
  int epsg() const { return epsg_; }
  const std::string& wkt() const { return wkt_; }  // empty when the file has no WKT VLR
  std::uint64_t count() const { return count_; }
  int point_format() const { return point_format_; }
  bool has_rgb() const { return rgb_offset_ > 0; }
  const std::array<double, 3>& scale() const { return scale_; }
  const std::array<double, 3>& offset() const { return offset_; }
  const std::array<double, 3>& min() const { return min_; }
  const std::array<double, 3>& max() const { return max_; }
  const std::vector<LasExtraDimension>& extras() const { return extras_; }
  const std::filesystem::path& path() const { return path_; }

  // Replaces `chunk`'s points with the next at most `max_points`; returns how many, 0 at the
  // end. Error(Input) when the file ends early.
  std::size_t read(LasPoints& chunk, std::size_t max_points);

 private:
  void parse_header();
  void parse_vlrs(std::uint32_t count, std::uint32_t header_size);
  void parse_extra_bytes(const std::string& payload);
  void read_record(const char* record, LasPoints& chunk) const;

  std::filesystem::path path_;
  std::ifstream in_;
  int epsg_ = 0;
  std::string wkt_;
  std::uint64_t count_ = 0, done_ = 0;
  int point_format_ = 0;
  std::size_t record_length_ = 0, rgb_offset_ = 0, extra_offset_ = 0;
  std::uint64_t data_offset_ = 0;
  std::array<double, 3> scale_{}, offset_{}, min_{}, max_{};
  std::vector<LasExtraDimension> extras_;
  std::vector<std::size_t> extra_offsets_;  // bytes from the start of the record
  std::vector<char> buffer_;
};

// The whole file in memory (small clouds, tests); prefer LasReader for large ones.
LasPoints read_las(const std::filesystem::path& path);

// OGC WKT (version 1, the one LAS 1.4 names) of EPSG:<code>; Error(Usage) when GDAL does not
// know the code. And back: the EPSG code GDAL identifies for a WKT, 0 when none.
std::string wkt_of_epsg(int epsg);
int epsg_of_wkt(const std::string& wkt);

}  // namespace diastereo::io
