#pragma once
// Internal to the io module: what raster_read.cpp and raster_write.cpp share about talking to
// GDAL (registration, error capture, dataset ownership, type mapping). Not a public header.

#include <cpl_error.h>
#include <gdal.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "diastereo/io/gdal.hpp"
#include "diastereo/io/raster.hpp"

namespace diastereo::io::detail {

// While alive, GDAL messages raised on this thread are collected instead of printed: our own
// Error carries what matters, and GDAL's stderr chatter would break the one-line error rule.
class GdalErrorCapture {
 public:
  GdalErrorCapture();
  ~GdalErrorCapture();
  GdalErrorCapture(const GdalErrorCapture&) = delete;
  GdalErrorCapture& operator=(const GdalErrorCapture&) = delete;

  bool has_failure() const;
  // The CE_Failure / CE_Fatal messages joined with "; " (warnings when there is no failure).
  std::string messages() const;
  // " (GDAL: <messages>)", or "" when GDAL said nothing.
  std::string suffix() const;
  // Forgets what was collected so far (e.g. warnings from an earlier step).
  void clear() { entries_.clear(); }

 private:
  static void CPL_STDCALL collect(CPLErr level, CPLErrorNum number, const char* message);
  std::vector<std::pair<CPLErr, std::string>> entries_;
};

struct DatasetCloser {
  void operator()(void* dataset) const {
    if (dataset) GDALClose(dataset);
  }
};
// Owns an open GDAL dataset; resetting it closes (and, for a written file, flushes) it.
using DatasetHandle = std::unique_ptr<void, DatasetCloser>;

PixelType pixel_type_of(GDALDataType type);

template <class T>
constexpr GDALDataType gdal_type_of();
template <>
constexpr GDALDataType gdal_type_of<std::uint8_t>() {
  return GDT_Byte;
}
template <>
constexpr GDALDataType gdal_type_of<std::uint16_t>() {
  return GDT_UInt16;
}
template <>
constexpr GDALDataType gdal_type_of<std::int16_t>() {
  return GDT_Int16;
}
template <>
constexpr GDALDataType gdal_type_of<std::uint32_t>() {
  return GDT_UInt32;
}
template <>
constexpr GDALDataType gdal_type_of<std::int32_t>() {
  return GDT_Int32;
}
template <>
constexpr GDALDataType gdal_type_of<float>() {
  return GDT_Float32;
}
template <>
constexpr GDALDataType gdal_type_of<double>() {
  return GDT_Float64;
}

}  // namespace diastereo::io::detail
