#pragma once
// The rasterization's options, declared once each (io/options.hpp): rasterize-dsm's flags, the
// config's /dsm section (docs/config.md) and dsm.json's params come from this table. The output
// format and creation options are the shared --of / --co of every tool (cli::Tool), and epsg is
// --t-srs on the command line, which also takes "EPSG:<code>".

#include "diastereo/dsm/rasterize_dsm.hpp"
#include "diastereo/io/options.hpp"

namespace diastereo::dsm {

const io::OptionTable<RasterizeJob>& rasterize_options();

}  // namespace diastereo::dsm
