#pragma once
// The rectification's options, declared once each (io/options.hpp): rpc-rectify's flags, the
// config's /rectification section (docs/config.md) and rect.json's params come from this
// table. Rows marked out of the config (roi_margin_px, virtual_grid, extend_left,
// survey_context_px) are the tool's alone: the pipeline sets them per tile.

#include "diastereo/io/options.hpp"
#include "diastereo/rectify/rpc_rectify.hpp"

namespace diastereo::rectify {

const io::OptionTable<RectifyJob>& rectify_options();

}  // namespace diastereo::rectify
