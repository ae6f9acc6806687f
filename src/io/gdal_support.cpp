#include "gdal_support.hpp"

#include <mutex>

namespace diastereo::io {

void ensure_gdal_registered() {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
}

}  // namespace diastereo::io

namespace diastereo::io::detail {

GdalErrorCapture::GdalErrorCapture() {
  CPLPushErrorHandlerEx(&GdalErrorCapture::collect, this);
  CPLErrorReset();
}

GdalErrorCapture::~GdalErrorCapture() {
  CPLPopErrorHandler();
}

void CPL_STDCALL GdalErrorCapture::collect(CPLErr level, CPLErrorNum, const char* message) {
  if (level == CE_Debug || level == CE_None) return;
  auto* self = static_cast<GdalErrorCapture*>(CPLGetErrorHandlerUserData());
  if (self) self->entries_.emplace_back(level, message ? message : "");
}

bool GdalErrorCapture::has_failure() const {
  for (const auto& [level, message] : entries_)
    if (level == CE_Failure || level == CE_Fatal) return true;
  return false;
}

std::string GdalErrorCapture::messages() const {
  const bool failures_only = has_failure();
  std::string joined;
  for (const auto& [level, message] : entries_) {
    if (failures_only && level == CE_Warning) continue;
    if (!joined.empty()) joined += "; ";
    joined += message;
  }
  return joined;
}

std::string GdalErrorCapture::suffix() const {
  const std::string text = messages();
  return text.empty() ? std::string() : " (GDAL: " + text + ")";
}

PixelType pixel_type_of(GDALDataType type) {
  switch (type) {
    case GDT_Byte: return PixelType::UInt8;
    case GDT_UInt16: return PixelType::UInt16;
    case GDT_Int16: return PixelType::Int16;
    case GDT_UInt32: return PixelType::UInt32;
    case GDT_Int32: return PixelType::Int32;
    case GDT_UInt64: return PixelType::UInt64;
    case GDT_Int64: return PixelType::Int64;
    case GDT_Float32: return PixelType::Float32;
    case GDT_Float64: return PixelType::Float64;
    case GDT_CInt16:
    case GDT_CInt32:
    case GDT_CFloat32:
    case GDT_CFloat64: return PixelType::Complex;
    default: return PixelType::Unknown;
  }
}

}  // namespace diastereo::io::detail
