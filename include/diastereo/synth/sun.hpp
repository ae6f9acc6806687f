#pragma once
// Where the sun is for a date, time and place (NOAA's solar position equations, good to about
// 0.1° between 1950 and 2050: plenty for shading and shadows of a synthetic scene).

#include <string>

namespace diastereo::synth {

struct SunPosition {
  double elevation_deg = 0;  // above the horizon
  double azimuth_deg = 0;    // clockwise from north, towards the sun
};

// `utc_iso8601` like "2014-10-05T16:01:38Z". Throws Error(Input) on a malformed date.
SunPosition sun_position(const std::string& utc_iso8601, double lon_deg, double lat_deg);

// Seconds since 1970-01-01T00:00:00Z of an ISO 8601 UTC date-time ("Z" or no zone suffix).
double parse_utc_seconds(const std::string& utc_iso8601);

}  // namespace diastereo::synth
