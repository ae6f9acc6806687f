#include "diastereo/dsm/sources.hpp"

#include <cctype>
#include <fstream>
#include <limits>

#include "diastereo/core/error.hpp"
#include "diastereo/io/las.hpp"
#include "diastereo/io/sidecar.hpp"

namespace diastereo::dsm {
namespace fs = std::filesystem;

void check_epsg_known(int epsg, const std::string& what) {
  try {
    io::CrsTransform("EPSG:" + std::to_string(epsg), "EPSG:4326");
  } catch (const Error&) {
    throw_input_error(what, ": EPSG:", epsg, " is not a coordinate reference system PROJ knows");
  }
}

namespace {

fs::path ply_of(const fs::path& input) {
  if (input.extension() != ".json") return input;
  const nlohmann::json doc = io::read_sidecar(input, kPointCloudKind);
  return io::resolve_from_sidecar(input, io::sidecar_field<std::string>(doc, "/cloud", input));
}

// By its signature, or its name (so that a damaged .las file gets the LAS reader's message).
bool is_las(const fs::path& file) {
  std::string extension = file.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension == ".las" || extension == ".laz") return true;
  std::ifstream in(file, std::ios::binary);
  char signature[4] = {};
  in.read(signature, 4);
  return in && std::string(signature, 4) == "LASF";
}

}  // namespace

CloudSource open_source(const fs::path& input, int fallback_epsg) {
  CloudSource source;
  source.given = input;
  source.ply = ply_of(input);
  source.las = is_las(source.ply);
  if (source.las) {
    const io::LasReader reader(source.ply);
    source.count = reader.count();
    source.epsg = reader.epsg();
  } else {
    const io::PlyReader reader(source.ply);
    source.count = reader.count();
    source.epsg = reader.epsg();
  }
  if (source.epsg == 0) {
    if (fallback_epsg <= 0)
      throw_input_error(source.ply.string(),
                        source.las ? ": the LAS file has no CRS EPSG code (WKT VLR or GeoTIFF "
                                     "keys); give the CRS of its coordinates with --crs EPSG"
                                   : ": the PLY has no \"comment crs EPSG:<code>\" header line; "
                                     "give the CRS of its coordinates with --crs EPSG");
    source.epsg = fallback_epsg;
    source.crs_from_option = true;
  }
  check_epsg_known(source.epsg, source.ply.string());
  return source;
}

void stream_points(const CloudSource& source, int target_epsg, const std::string& target_crs,
                   std::size_t chunk_points,
                   const std::function<void(const std::vector<double>& xyz)>& visit) {
  std::unique_ptr<io::CrsTransform> transform;
  if (source.epsg != target_epsg)
    transform =
        std::make_unique<io::CrsTransform>("EPSG:" + std::to_string(source.epsg), target_crs);
  const auto transformed_visit = [&](std::vector<double>& xyz) {
    if (transform)
      for (std::size_t i = 0; i < xyz.size() / 3; ++i)
        if (!transform->forward(xyz[3 * i], xyz[3 * i + 1]))
          xyz[3 * i] = std::numeric_limits<double>::quiet_NaN();
    visit(xyz);
  };
  if (source.las) {
    io::LasReader reader(source.ply);
    io::LasPoints chunk;
    while (reader.read(chunk, chunk_points) > 0) transformed_visit(chunk.xyz);
    return;
  }
  io::PlyReader reader(source.ply);
  io::PlyCloud chunk;
  while (reader.read(chunk, chunk_points) > 0) transformed_visit(chunk.xyz);
}

}  // namespace diastereo::dsm

namespace diastereo::dsm {

int parse_epsg(const std::string& text, const std::string& option) {
  std::string digits = text;
  if (digits.size() > 5 && (digits.substr(0, 5) == "EPSG:" || digits.substr(0, 5) == "epsg:"))
    digits = digits.substr(5);
  const bool ok = !digits.empty() && digits.size() <= 9 &&
                  digits.find_first_not_of("0123456789") == std::string::npos;
  if (!ok || std::stoi(digits) <= 0)
    throw_usage_error(option, " must be an EPSG code such as 32631 or EPSG:32631, got \"", text,
                      "\"");
  return std::stoi(digits);
}

}  // namespace diastereo::dsm
