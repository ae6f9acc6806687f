#pragma once
// Renders one satellite view of a synthetic scene: ray casting of the height field with
// occlusions, supersampling, Lambertian shading with sky light, cast shadows, seasonal
// appearance (vegetation, snow, wet ground), haze, gain/offset, noise and 11-bit quantisation.

#include <cstdint>
#include <string>

#include "diastereo/core/execution.hpp"
#include "diastereo/core/image.hpp"
#include "diastereo/core/names.hpp"
#include "diastereo/synth/camera.hpp"
#include "diastereo/synth/heightfield.hpp"
#include "diastereo/synth/scene.hpp"
#include "diastereo/synth/sun.hpp"

namespace diastereo::synth {

enum class Season { Summer, Autumn, LeafOff, Snow };
const NameTable<Season>& season_names();  // summer, autumn, leaf-off, snow
inline const char* to_string(Season season) {
  return season_names().name(season).c_str();
}
Season season_for_month(int month, double latitude);  // Dec–Feb leaf-off, Sep–Nov autumn (north)

struct Radiometry {
  Season season = Season::Summer;
  bool wet_ground = false;
  double gain = 1.0, offset_dn = 30.0;  // DN = gain·exposure·radiance·2047 + offset
  double haze = 0.05;                   // share of path radiance added
  double noise_dn = 4.0;                // Gaussian sensor noise, DN
  double ambient = 0.25;                // sky light relative to direct sun
  int supersampling = 3;                // rays per pixel per axis
  bool rgb = false;                     // 3 bands instead of panchromatic
  std::uint64_t noise_seed = 1;
};

struct RenderedView {
  Image<std::uint16_t> image;  // 1 or 3 bands, 11-bit values
  Image<double> xyz;        // E, N, h of the surface seen at each pixel centre (NaN: none); double,
                            // since float32 rounds UTM northings to 0.25 m
  Image<std::uint8_t> lit;  // 1 where the point seen at the pixel centre is in sunlight
};

RenderedView render_view(const Scene& scene, const SurfaceRasters& surface,
                         const HeightField& field, const PushbroomCamera& camera,
                         const SunPosition& sun, const Radiometry& radiometry,
                         const Execution& execution);

}  // namespace diastereo::synth
