#pragma once
// The triangulation's options, declared once each (io/options.hpp): triangulate's flags, the
// config's /triangulation section (docs/config.md) and the heights sidecar's params come from
// this table. Rows out of the config (exact, height_tolerance_m, max_iterations, gsd_m) are the
// tool's alone.

#include "diastereo/io/options.hpp"
#include "diastereo/triangulate/triangulate.hpp"

namespace diastereo::triangulate {

const io::OptionTable<TriangulateJob>& triangulate_options();

}  // namespace diastereo::triangulate
