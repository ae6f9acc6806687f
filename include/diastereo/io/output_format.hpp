#pragma once
// What a tool's --of / --co choose for the rasters it writes (GDAL's convention): the driver and
// its creation options. Jobs hold one, so the choice has a single owner from the command line to
// io::write_raster.

#include <string>
#include <vector>

namespace diastereo::io {

struct OutputFormat {
  std::string format = "GTiff";                 // "GTiff" or "COG"
  std::vector<std::string> creation_options{};  // KEY=VALUE, over our defaults
};

// The formats write_raster makes; the --of choices.
inline const std::vector<std::string>& output_formats() {
  static const std::vector<std::string> formats{"GTiff", "COG"};
  return formats;
}

// A GDAL creation option as KEY=VALUE (a key before the '='): the one test of --co, of a
// config's creation_options and of write_raster.
inline bool is_creation_option(const std::string& option) {
  const std::size_t equals = option.find('=');
  return equals != std::string::npos && equals > 0;
}

}  // namespace diastereo::io
