#pragma once
// The one place GDAL's drivers are registered (every module that opens a dataset asks here).

namespace diastereo::io {

// GDALAllRegister once per process, from whichever thread asks first.
void ensure_gdal_registered();

}  // namespace diastereo::io
