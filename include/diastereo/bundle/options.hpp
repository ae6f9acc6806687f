#pragma once
// The bundle adjustment's options, declared once each (io/options.hpp): bundle-adjust's flags,
// their checks and bundle.json's params come from this table.

#include "diastereo/bundle/bundle_adjust.hpp"
#include "diastereo/io/options.hpp"

namespace diastereo::bundle {

const io::OptionTable<BundleJob>& bundle_options();

}  // namespace diastereo::bundle
