#include <cmath>
#include <cstdio>

#include "diastereo/rpc/write.hpp"

namespace diastereo::rpc {
namespace {

std::string number(double v) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

std::string coefficients(const Polynomial& p) {
  std::string out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (i) out += ' ';
    out += number(p[i]);
  }
  return out;
}

}  // namespace

std::map<std::string, std::string> to_gdal_metadata(const RpcModel& m) {
  return {{"LINE_OFF", number(m.row_offset)},
          {"SAMP_OFF", number(m.col_offset)},
          {"LAT_OFF", number(m.lat_offset)},
          {"LONG_OFF", number(m.lon_offset)},
          {"HEIGHT_OFF", number(m.alt_offset)},
          {"LINE_SCALE", number(m.row_scale)},
          {"SAMP_SCALE", number(m.col_scale)},
          {"LAT_SCALE", number(m.lat_scale)},
          {"LONG_SCALE", number(m.lon_scale)},
          {"HEIGHT_SCALE", number(m.alt_scale)},
          {"LINE_NUM_COEFF", coefficients(m.row_num)},
          {"LINE_DEN_COEFF", coefficients(m.row_den)},
          {"SAMP_NUM_COEFF", coefficients(m.col_num)},
          {"SAMP_DEN_COEFF", coefficients(m.col_den)},
          {"MIN_LONG", number(m.lon_offset - std::abs(m.lon_scale))},
          {"MAX_LONG", number(m.lon_offset + std::abs(m.lon_scale))},
          {"MIN_LAT", number(m.lat_offset - std::abs(m.lat_scale))},
          {"MAX_LAT", number(m.lat_offset + std::abs(m.lat_scale))}};
}

}  // namespace diastereo::rpc
