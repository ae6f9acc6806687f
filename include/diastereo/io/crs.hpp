#pragma once
// Coordinate reference systems through PROJ: longitude/latitude ↔ projected (UTM) coordinates,
// always in (x = easting or longitude, y = northing or latitude) order.

#include <memory>
#include <string>

namespace diastereo::io {

// EPSG code of the UTM zone of (lon, lat): 326zz north, 327zz south (zone = ⌊(lon+180)/6⌋+1).
int utm_epsg_for(double lon, double lat);

class CrsTransform {
 public:
  // `from` and `to` are anything PROJ accepts ("EPSG:4326", "EPSG:32617", WKT, PROJ strings).
  // Throws Error(Input) naming the CRS when PROJ does not know it.
  CrsTransform(const std::string& from, const std::string& to);
  ~CrsTransform();
  CrsTransform(CrsTransform&&) noexcept;
  CrsTransform& operator=(CrsTransform&&) noexcept;

  // Transforms in place; returns false (leaving NaN) when the point cannot be transformed.
  bool forward(double& x, double& y) const;
  bool inverse(double& x, double& y) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace diastereo::io
