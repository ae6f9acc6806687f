#pragma once
// The rendered surface: bilinear interpolation of the DSM between cell centres (edge cells
// extend beyond the grid), with ray intersection accelerated by a coarse max-height grid.

#include <Eigen/Core>
#include <optional>

#include "diastereo/core/image.hpp"
#include "diastereo/synth/camera.hpp"
#include "diastereo/synth/scene.hpp"

namespace diastereo::synth {

class HeightField {
 public:
  // `dsm` sampled at cell centres of the north-up grid with top-left corner (origin_e, origin_n).
  HeightField(double origin_e, double origin_n, double gsd, const Image<float>& dsm);
  HeightField(const Scene& scene, const Image<float>& dsm)
      : HeightField(scene.origin_e, scene.origin_n, scene.spec.gsd_m, dsm) {}
  explicit HeightField(const SurfaceRasters& s)
      : HeightField(s.origin_e, s.origin_n, s.gsd_m, s.dsm) {}

  double origin_e() const { return origin_e_; }
  double origin_n() const { return origin_n_; }
  double gsd() const { return gsd_; }
  int width() const { return width_; }
  int height() const { return height_; }

  double height(double e, double n) const;
  // Upward unit normal of the bilinear patch at (E, N).
  Eigen::Vector3d normal(double e, double n) const;
  // Nearest cell of (E, N), clamped to the grid.
  void nearest_cell(double e, double n, int& col, int& row) const;
  double min_height() const { return min_h_; }
  double max_height() const { return max_h_; }

  // First point where the ray meets the surface (between max_height and min_height).
  std::optional<Eigen::Vector3d> intersect(const Ray& ray) const;
  // True when the segment from `point` towards `to_sun` (unit, upward) clears the surface.
  bool sees_sky(const Eigen::Vector3d& point, const Eigen::Vector3d& to_sun) const;

 private:
  double grid_x(double e) const { return (e - origin_e_) / gsd_ - 0.5; }
  double grid_y(double n) const { return (origin_n_ - n) / gsd_ - 0.5; }
  double block_max(double e, double n) const;
  double safe_advance(const Ray& ray, double s) const;

  const Image<float>& dsm_;
  double origin_e_, origin_n_, gsd_;
  int width_, height_;
  double min_h_ = 0, max_h_ = 0;
  static constexpr int kBlock = 8;
  Image<float> block_max_;  // max over each kBlock×kBlock block and its 1-cell rim
};

}  // namespace diastereo::synth
