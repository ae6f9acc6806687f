#include "diastereo/synth/sun.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "diastereo/core/error.hpp"

namespace diastereo::synth {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Days from civil date (proleptic Gregorian), Howard Hinnant's algorithm.
long days_from_civil(int y, unsigned m, unsigned d) {
  y -= m <= 2;
  const long era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<long>(doe) - 719468;
}

}  // namespace

double parse_utc_seconds(const std::string& text) {
  int y = 0, mo = 0, d = 0, h = 0, mi = 0;
  double s = 0;
  char tail[8] = {0};
  const int n =
      std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d:%2d:%lf%7s", &y, &mo, &d, &h, &mi, &s, tail);
  const bool zone_ok = n == 6 || (n == 7 && std::string(tail) == "Z");
  if (n < 6 || !zone_ok || mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 || s < 0 ||
      s >= 61)
    throw_input_error("date-time '", text, "': expected ISO 8601 UTC like 2014-10-05T16:01:38Z");
  return days_from_civil(y, static_cast<unsigned>(mo), static_cast<unsigned>(d)) * 86400.0 +
         h * 3600.0 + mi * 60.0 + s;
}

SunPosition sun_position(const std::string& utc, double lon, double lat) {
  const double seconds = parse_utc_seconds(utc);
  const double julian_day = seconds / 86400.0 + 2440587.5;
  const double t = (julian_day - 2451545.0) / 36525.0;  // Julian centuries since J2000

  const double mean_long = std::fmod(280.46646 + t * (36000.76983 + t * 0.0003032), 360.0);
  const double mean_anom = 357.52911 + t * (35999.05029 - 0.0001537 * t);
  const double ecc = 0.016708634 - t * (0.000042037 + 0.0000001267 * t);
  const double center = std::sin(mean_anom * kDeg) * (1.914602 - t * (0.004817 + 0.000014 * t)) +
                        std::sin(2 * mean_anom * kDeg) * (0.019993 - 0.000101 * t) +
                        std::sin(3 * mean_anom * kDeg) * 0.000289;
  const double true_long = mean_long + center;
  const double omega = 125.04 - 1934.136 * t;
  const double apparent_long = true_long - 0.00569 - 0.00478 * std::sin(omega * kDeg);
  const double mean_obliq =
      23.0 + (26.0 + (21.448 - t * (46.815 + t * (0.00059 - t * 0.001813))) / 60.0) / 60.0;
  const double obliq = mean_obliq + 0.00256 * std::cos(omega * kDeg);
  const double declination = std::asin(std::sin(obliq * kDeg) * std::sin(apparent_long * kDeg));

  const double yv = std::tan(obliq * kDeg / 2) * std::tan(obliq * kDeg / 2);
  const double eq_time_min =
      4.0 / kDeg *
      (yv * std::sin(2 * mean_long * kDeg) - 2 * ecc * std::sin(mean_anom * kDeg) +
       4 * ecc * yv * std::sin(mean_anom * kDeg) * std::cos(2 * mean_long * kDeg) -
       0.5 * yv * yv * std::sin(4 * mean_long * kDeg) -
       1.25 * ecc * ecc * std::sin(2 * mean_anom * kDeg));

  const double minutes_utc = std::fmod(seconds, 86400.0) / 60.0;
  const double true_solar_min =
      std::fmod(minutes_utc + eq_time_min + 4.0 * lon + 1440.0 * 2, 1440.0);
  const double hour_angle = (true_solar_min / 4.0 - 180.0) * kDeg;

  const double phi = lat * kDeg;
  const double cos_zenith = std::sin(phi) * std::sin(declination) +
                            std::cos(phi) * std::cos(declination) * std::cos(hour_angle);
  const double zenith = std::acos(std::clamp(cos_zenith, -1.0, 1.0));
  // Azimuth clockwise from north, from the east and north components of the sun direction.
  const double east = -std::sin(hour_angle) * std::cos(declination);
  const double north = std::cos(phi) * std::sin(declination) -
                       std::sin(phi) * std::cos(declination) * std::cos(hour_angle);
  double azimuth = std::atan2(east, north) / kDeg;
  if (azimuth < 0) azimuth += 360.0;
  return {90.0 - zenith / kDeg, azimuth};
}

}  // namespace diastereo::synth
