// The named datasets users start from: each a scene and a set of dated views.

#include <cmath>
#include <cstdio>

#include "diastereo/core/error.hpp"
#include "diastereo/synth/noise.hpp"
#include "diastereo/synth/synth_scene.hpp"

namespace diastereo::synth {
namespace {

ViewSpec view(const std::string& name, const std::string& when, double incidence, double azimuth) {
  ViewSpec v;
  v.name = name;
  v.datetime_utc = when;
  v.incidence_deg = incidence;
  v.azimuth_deg = azimuth;
  return v;
}

// Along-track stereo a minute apart: fore and aft looks, same sun, same cars, same season.
DatasetSpec synchronic() {
  DatasetSpec d;
  d.preset = "synchronic";
  d.views = {view("left", "2015-10-15T16:05:00Z", 14, 20),
             view("right", "2015-10-15T16:06:00Z", 16, 170)};
  return d;
}

// Winter with snow against summer: other sun, other cars, the same town.
DatasetSpec diachronic() {
  DatasetSpec d;
  d.preset = "diachronic";
  ViewSpec winter = view("winter", "2015-01-21T16:10:00Z", 18, 60);
  winter.season = "snow";
  ViewSpec summer = view("summer", "2015-07-09T15:55:00Z", 22, 230);
  summer.wet_ground = true;
  summer.haze = 0.12;
  d.views = {winter, summer};
  return d;
}

// Towers, steep looks and a low winter sun: a wide disparity range and long shadows.
DatasetSpec hard() {
  DatasetSpec d;
  d.preset = "hard";
  d.scene.tall_buildings = 6;
  d.scene.max_height_m = 60;
  d.scene.relief_m = 8;
  d.views = {view("left", "2015-12-10T13:40:00Z", 28, 80),
             view("right", "2015-12-10T13:41:00Z", 30, 260)};
  return d;
}

// `count` views spread over a year with varied geometry, for pair selection.
DatasetSpec multidate(int count) {
  if (count < 2 || count > 64)
    throw_usage_error("multidate preset needs 2 to 64 views, got ", count);
  DatasetSpec d;
  d.preset = "multidate";
  Random rng(2015);
  for (int i = 0; i < count; ++i) {
    const int day_of_year = 10 + static_cast<int>(std::lround(345.0 * i / (count - 1)));
    static const int month_days[] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
    int month = 0, day = day_of_year;
    while (day > month_days[month]) day -= month_days[month++];
    char when[32];
    std::snprintf(when, sizeof when, "2015-%02d-%02dT%02d:%02d:00Z", month + 1, day, 15 + i % 2,
                  30 + i % 25);
    char name[16];
    std::snprintf(name, sizeof name, "view_%02d", i + 1);
    // Drawn one statement each: as two arguments of one call their order would be the
    // compiler's (GCC and clang differ, and so did the scenes). This is GCC's old order.
    const double azimuth = rng.uniform(0, 360);
    const double incidence = rng.uniform(8, 30);
    d.views.push_back(view(name, when, incidence, azimuth));
  }
  return d;
}

}  // namespace

std::vector<std::string> preset_names() {
  return {"synchronic", "diachronic", "multidate", "hard"};
}

DatasetSpec preset_spec(const std::string& name, int multidate_views) {
  if (name == "synchronic") return synchronic();
  if (name == "diachronic") return diachronic();
  if (name == "multidate") return multidate(multidate_views);
  if (name == "hard") return hard();
  throw_usage_error("unknown preset '", name,
                    "': expected synchronic, diachronic, multidate or hard");
}

}  // namespace diastereo::synth
