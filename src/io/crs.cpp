#include "diastereo/io/crs.hpp"

#include <proj.h>

#include <cmath>
#include <limits>
#include <mutex>

#include "diastereo/core/error.hpp"

namespace diastereo::io {

int utm_epsg_for(double lon, double lat) {
  if (!std::isfinite(lon) || !std::isfinite(lat) || lat < -90 || lat > 90)
    throw_input_error("no UTM zone for lon ", lon, ", lat ", lat);
  const double wrapped = std::fmod(std::fmod(lon + 180.0, 360.0) + 360.0, 360.0);
  const int zone = std::min(60, static_cast<int>(std::floor(wrapped / 6.0)) + 1);
  return (lat >= 0 ? 32600 : 32700) + zone;
}

// A PROJ context per transform: PJ objects are not thread-safe, so calls are serialised; the
// hot paths transform whole grids once, not per pixel through this class.
struct CrsTransform::Impl {
  PJ_CONTEXT* context = nullptr;
  PJ* transform = nullptr;
  mutable std::mutex mutex;
  ~Impl() {
    if (transform) proj_destroy(transform);
    if (context) proj_context_destroy(context);
  }
};

CrsTransform::CrsTransform(const std::string& from, const std::string& to)
    : impl_(std::make_unique<Impl>()) {
  impl_->context = proj_context_create();
  proj_log_level(impl_->context, PJ_LOG_NONE);
  PJ* raw = proj_create_crs_to_crs(impl_->context, from.c_str(), to.c_str(), nullptr);
  if (!raw)
    throw_input_error("unknown coordinate reference system: cannot transform ", from, " to ", to);
  impl_->transform = proj_normalize_for_visualization(impl_->context, raw);
  proj_destroy(raw);
  if (!impl_->transform) throw_input_error("cannot normalise axis order of ", from, " → ", to);
}

CrsTransform::~CrsTransform() = default;
CrsTransform::CrsTransform(CrsTransform&&) noexcept = default;
CrsTransform& CrsTransform::operator=(CrsTransform&&) noexcept = default;

namespace {
bool apply(PJ* transform, PJ_DIRECTION direction, double& x, double& y) {
  PJ_COORD c = proj_coord(x, y, 0, 0);
  c = proj_trans(transform, direction, c);
  x = c.xy.x;
  y = c.xy.y;
  if (!std::isfinite(x) || !std::isfinite(y) || x == HUGE_VAL) {
    x = y = std::numeric_limits<double>::quiet_NaN();
    return false;
  }
  return true;
}
}  // namespace

bool CrsTransform::forward(double& x, double& y) const {
  std::lock_guard lock(impl_->mutex);
  return apply(impl_->transform, PJ_FWD, x, y);
}

bool CrsTransform::inverse(double& x, double& y) const {
  std::lock_guard lock(impl_->mutex);
  return apply(impl_->transform, PJ_INV, x, y);
}

}  // namespace diastereo::io
