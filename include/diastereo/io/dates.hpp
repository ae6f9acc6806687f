#pragma once
// Acquisition dates of images and the season distance that labels pairs synchronic or
// diachronic (docs/design/evaluation.md §2.1-2.2).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace diastereo::io {

// A UTC calendar date; the time of day is dropped, as the reference does.
struct CalendarDate {
  int year = 0, month = 0, day = 0;
  friend bool operator==(const CalendarDate&, const CalendarDate&) = default;
};

std::string to_iso(const CalendarDate& date);  // "YYYY-MM-DD"

// The acquisition time formats images carry, reduced to the UTC date:
//   "YYYY:MM:DD HH:MM:SS"                        TIFFTAG_DATETIME (taken as UTC)
//   "YYYY-MM-DD[THH:MM[:SS[.fff]]][Z|±HH[:MM]]"  ISO 8601 (DigitalGlobe firstLineTime, ours)
//   "CCYYMMDDhhmmss"                             NITF IDATIM
// An offset moves the date to UTC (23:30-05:00 is the next day). Error(Input) naming `source`
// and the text otherwise, including impossible dates (2015-02-30).
CalendarDate parse_acquisition_date(const std::string& text, const std::string& source);

// Day of the year in the non-leap year 2001 (1 … 365); 29 February counts as 28 February.
int day_of_year_ignoring_leap(const CalendarDate& date);

// Circular day-of-year distance min(|a − b|, 365 − |a − b|): the year is ignored, only the
// season counts (docs/design/evaluation.md §2.2). 0 … 182.
int circular_day_distance(const CalendarDate& a, const CalendarDate& b);

struct AcquisitionDate {
  CalendarDate date;
  std::string source;  // where it came from, e.g. "TIFFTAG_DATETIME" or "a.IMD firstLineTime"
};

// From the image and the files beside it, first found wins: the DigitalGlobe IMD beside it
// (<stem>.IMD or .imd, its first firstLineTime, the paper's source), NITF_IDATIM, then
// TIFFTAG_DATETIME. Empty when none says. Error(Input) for a date that is there but malformed.
std::optional<AcquisitionDate> acquisition_date_from_image(const std::filesystem::path& image);

// A table of `image,datetime` rows (CSV with that header), e.g. written by hand for a set of
// images whose files carry no usable date.
class DateTable {
 public:
  // Error(Input) naming the file and line for a malformed row or a repeated image.
  static DateTable read_csv(const std::filesystem::path& path);

  // The row whose image is `image` as written, else the only row with the same file name, else
  // the only one with the same stem (so "12" finds 12.IMD's date for 12.tif). Error(Input) when
  // several rows match equally well.
  std::optional<AcquisitionDate> find(const std::filesystem::path& image) const;

 private:
  struct Row {
    std::string image;
    CalendarDate date;
  };
  std::filesystem::path path_;
  std::vector<Row> rows_;
};

}  // namespace diastereo::io
