#pragma once
// GDAL's RPC transformer as an independent implementation to compare ours against.
//
// Its pixel convention, worked out from GDAL's alg/gdal_rpc.cpp and checked by
// GdalAgreement.PixelConventionIsHalfPixelShift: GDAL treats the RPC's LINE_OFF/SAMP_OFF as
// referring to pixel *corners*, so GDAL pixel (512, 512) is our (511.5, 511.5); in general
// gdal = ours + 0.5 on both axes. Heights: the z passed is used as is (plus RPC_HEIGHT when
// that option is set, which we never do); no DEM.

#include <gdal_alg.h>

#include <array>
#include <stdexcept>
#include <string>

#include "diastereo/rpc/model.hpp"

namespace diastereo::test {

class GdalRpcTransformer {
 public:
  // `pixel_error_threshold` is GDAL's stopping rule for localization (default 0.1 px).
  GdalRpcTransformer(const rpc::RpcModel& m, double pixel_error_threshold) {
    GDALRPCInfoV2 info{};
    info.dfLINE_OFF = m.row_offset;
    info.dfSAMP_OFF = m.col_offset;
    info.dfLAT_OFF = m.lat_offset;
    info.dfLONG_OFF = m.lon_offset;
    info.dfHEIGHT_OFF = m.alt_offset;
    info.dfLINE_SCALE = m.row_scale;
    info.dfSAMP_SCALE = m.col_scale;
    info.dfLAT_SCALE = m.lat_scale;
    info.dfLONG_SCALE = m.lon_scale;
    info.dfHEIGHT_SCALE = m.alt_scale;
    for (int i = 0; i < 20; ++i) {
      info.adfLINE_NUM_COEFF[i] = m.row_num[i];
      info.adfLINE_DEN_COEFF[i] = m.row_den[i];
      info.adfSAMP_NUM_COEFF[i] = m.col_num[i];
      info.adfSAMP_DEN_COEFF[i] = m.col_den[i];
    }
    info.dfMIN_LONG = -180;
    info.dfMAX_LONG = 180;
    info.dfMIN_LAT = -90;
    info.dfMAX_LAT = 90;
    char* options[] = {const_cast<char*>("RPC_MAX_ITERATIONS=100"), nullptr};
    handle_ = GDALCreateRPCTransformerV2(&info, FALSE, pixel_error_threshold, options);
    if (!handle_) throw std::runtime_error("GDALCreateRPCTransformerV2 failed");
  }
  ~GdalRpcTransformer() { GDALDestroyRPCTransformer(handle_); }
  GdalRpcTransformer(const GdalRpcTransformer&) = delete;
  GdalRpcTransformer& operator=(const GdalRpcTransformer&) = delete;

  // Ground → GDAL pixel/line. Returns false when GDAL reports failure.
  bool project(double lon, double lat, double h, double& pixel, double& line) const {
    double x = lon, y = lat, z = h;
    int ok = 0;
    GDALRPCTransform(handle_, TRUE, 1, &x, &y, &z, &ok);
    pixel = x;
    line = y;
    return ok != 0;
  }
  // GDAL pixel/line + height → ground.
  bool localize(double pixel, double line, double h, double& lon, double& lat) const {
    double x = pixel, y = line, z = h;
    int ok = 0;
    GDALRPCTransform(handle_, FALSE, 1, &x, &y, &z, &ok);
    lon = x;
    lat = y;
    return ok != 0;
  }

 private:
  void* handle_ = nullptr;
};

}  // namespace diastereo::test
