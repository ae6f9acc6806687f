// Acquisition dates (io/dates.hpp): the formats images carry, the season distance that labels
// pairs, and the CSV table of dates a user gives.

#include "diastereo/io/dates.hpp"

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace diastereo::io {
namespace {

namespace fs = std::filesystem;
using diastereo::test::error_from;
using diastereo::test::ScratchDir;
using diastereo::test::write_text;

CalendarDate date(const std::string& text) {
  return parse_acquisition_date(text, "test");
}

TEST(AcquisitionDate, ReadsTheFormatsImagesCarry) {
  EXPECT_EQ(date("2015:10:15 16:05:00"), (CalendarDate{2015, 10, 15}));          // TIFFTAG_DATETIME
  EXPECT_EQ(date("2014-11-20T16:32:45.123456Z"), (CalendarDate{2014, 11, 20}));  // IMD
  EXPECT_EQ(date("2014-11-20"), (CalendarDate{2014, 11, 20}));
  EXPECT_EQ(date("20141120163245"), (CalendarDate{2014, 11, 20}));  // NITF IDATIM
  // Offsets give the UTC date.
  EXPECT_EQ(date("2015-12-31T23:30:00-05:00"), (CalendarDate{2016, 1, 1}));
  EXPECT_EQ(date("2015-03-01T00:30:00+0100"), (CalendarDate{2015, 2, 28}));
  EXPECT_EQ(date("2016-03-01T01:00+02"), (CalendarDate{2016, 2, 29}));
  EXPECT_EQ(to_iso({2015, 1, 2}), "2015-01-02");
}

TEST(AcquisitionDate, RefusesWhatIsNotADate) {
  for (const char* bad : {"2015-02-30", "2015:13:01 00:00:00", "yesterday", "2015-01-01T25:00:00Z",
                          "2015-01-01T10:00:00+2", "15-01-01", ""}) {
    const Error e = error_from([&] { parse_acquisition_date(bad, "x.tif TIFFTAG_DATETIME"); });
    EXPECT_EQ(e.kind(), ErrorKind::Input) << bad;
    EXPECT_NE(std::string(e.what()).find("x.tif TIFFTAG_DATETIME"), std::string::npos) << e.what();
  }
}

TEST(CircularDayDistance, IgnoresTheYearAndWrapsAround) {
  EXPECT_EQ(circular_day_distance(date("2015-01-01"), date("2015-12-31")), 1);
  EXPECT_EQ(circular_day_distance(date("2015-06-01"), date("2019-06-20")), 19);
  EXPECT_EQ(circular_day_distance(date("2015-01-21"), date("2015-07-09")), 169);
  EXPECT_EQ(circular_day_distance(date("2015-01-01"), date("2015-07-03")), 182);  // the most
  // 29 February is 28 February of 2001.
  EXPECT_EQ(circular_day_distance(date("2016-02-29"), date("2015-02-28")), 0);
  EXPECT_EQ(circular_day_distance(date("2016-02-29"), date("2016-03-01")), 1);
  EXPECT_EQ(day_of_year_ignoring_leap(date("2016-12-31")), 365);
  EXPECT_EQ(circular_day_distance(date("2015-10-15"), date("2015-11-14")), 30);
  EXPECT_EQ(circular_day_distance(date("2015-10-15"), date("2015-11-15")), 31);
}

TEST(DateTable, FindsImagesByPathThenNameThenStem) {
  ScratchDir dir;
  write_text(dir / "dates.csv",
             "image,datetime\ndata/a.tif,2015-01-02T10:00:00Z\nb.tif,2015:03:04 10:00:00\n12,"
             "2015-05-06\n");
  const DateTable table = DateTable::read_csv(dir / "dates.csv");
  EXPECT_EQ(table.find("data/a.tif")->date, (CalendarDate{2015, 1, 2}));
  EXPECT_EQ(table.find("elsewhere/b.tif")->date, (CalendarDate{2015, 3, 4}));
  EXPECT_EQ(table.find("OMA/12.tif")->date, (CalendarDate{2015, 5, 6}));
  EXPECT_FALSE(table.find("c.tif"));
  write_text(dir / "twice.csv", "image,datetime\na.tif,2015-01-02\na.tif,2015-01-03\n");
  EXPECT_NE(std::string(error_from([&] { DateTable::read_csv(dir / "twice.csv"); }).what())
                .find("twice.csv:3"),
            std::string::npos);
  write_text(dir / "header.csv", "file,date\na.tif,2015-01-02\n");
  EXPECT_EQ(error_from([&] { DateTable::read_csv(dir / "header.csv"); }).kind(), ErrorKind::Input);
}

}  // namespace
}  // namespace diastereo::io
