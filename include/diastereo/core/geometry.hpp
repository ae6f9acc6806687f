#pragma once
// Small value types shared by every stage. Image points follow docs/architecture.md §3: (x, y) =
// (column, row), 0-based, integer coordinates at pixel centres.

#include <array>
#include <cmath>

namespace diastereo {

// A continuous box of an image: [x, x + width] × [y, y + height] in pixel coordinates.
struct Box {
  double x = 0, y = 0, width = 0, height = 0;
};

struct Point2 {
  double x = 0.0;
  double y = 0.0;
  friend bool operator==(const Point2&, const Point2&) = default;
};

// A geographic point: degrees of WGS84 longitude and latitude, metres above the ellipsoid.
struct GeoPoint {
  double lon = 0.0;
  double lat = 0.0;
  double h = 0.0;
  friend bool operator==(const GeoPoint&, const GeoPoint&) = default;
};

// An integer pixel window of an image: columns [x, x + width), rows [y, y + height).
struct Window {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
  friend bool operator==(const Window&, const Window&) = default;
  bool empty() const { return width <= 0 || height <= 0; }
};

inline double distance(const Point2& a, const Point2& b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

}  // namespace diastereo
