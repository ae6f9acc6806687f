#include "diastereo/synth/sun.hpp"

#include <gtest/gtest.h>

#include "diastereo/core/error.hpp"

namespace diastereo::synth {
namespace {

TEST(SunPosition, MatchesTheDfc2019Metadata) {
  // JAX_068_001_RGB.json: acquired 2014-10-05 16:01:38 UTC, sun elevation 50.8°, azimuth 150.3°.
  const SunPosition s = sun_position("2014-10-05T16:01:38Z", -81.66378, 30.34875);
  EXPECT_NEAR(s.elevation_deg, 50.8, 0.3);
  EXPECT_NEAR(s.azimuth_deg, 150.3, 0.3);
}

TEST(SunPosition, WinterNoonIsLowInTheSouth) {
  // Solar noon near the winter solstice at 45°N on the Greenwich meridian: 90 − 45 − 23.44.
  const SunPosition s = sun_position("2020-12-21T12:02:00Z", 0.0, 45.0);
  EXPECT_NEAR(s.elevation_deg, 21.56, 0.2);
  EXPECT_NEAR(s.azimuth_deg, 180.0, 1.0);
}

TEST(SunPosition, MalformedDatesAreRefused) {
  EXPECT_THROW(sun_position("2020-13-01T10:00:00Z", 0, 0), Error);
  EXPECT_THROW(sun_position("yesterday", 0, 0), Error);
  EXPECT_THROW(sun_position("2020-01-01T10:00:00+02", 0, 0), Error);
}

TEST(ParseUtcSeconds, KnownEpochs) {
  EXPECT_DOUBLE_EQ(parse_utc_seconds("1970-01-01T00:00:00Z"), 0.0);
  EXPECT_DOUBLE_EQ(parse_utc_seconds("2000-03-01T00:00:01"), 951868801.0);
}

}  // namespace
}  // namespace diastereo::synth
