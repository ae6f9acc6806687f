#include "diastereo/io/dates.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <regex>
#include <sstream>

#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/raster.hpp"

namespace diastereo::io {
namespace {

namespace fs = std::filesystem;
namespace chr = std::chrono;

// Reads the `count` digits at `pos` as a number; -1 when any of them is not a digit.
int digits_at(const std::string& s, std::size_t pos, std::size_t count) {
  if (pos + count > s.size()) return -1;
  int value = 0;
  for (std::size_t i = pos; i < pos + count; ++i) {
    if (!std::isdigit(static_cast<unsigned char>(s[i]))) return -1;
    value = value * 10 + (s[i] - '0');
  }
  return value;
}

[[noreturn]] void bad_date(const std::string& text, const std::string& source,
                           const std::string& why) {
  throw_input_error(source, ": acquisition date '", text, "' ", why,
                    " (expected YYYY-MM-DDTHH:MM:SSZ, 'YYYY:MM:DD HH:MM:SS' or CCYYMMDDhhmmss)");
}

chr::sys_days valid_day(int y, int m, int d, const std::string& text, const std::string& source) {
  const chr::year_month_day ymd{chr::year{y}, chr::month{static_cast<unsigned>(m)},
                                chr::day{static_cast<unsigned>(d)}};
  if (y < 0 || m < 1 || d < 1 || !ymd.ok()) bad_date(text, source, "is not a calendar date");
  return chr::sys_days(ymd);
}

CalendarDate to_calendar(chr::sys_days day) {
  const chr::year_month_day ymd(day);
  return {static_cast<int>(ymd.year()), static_cast<int>(static_cast<unsigned>(ymd.month())),
          static_cast<int>(static_cast<unsigned>(ymd.day()))};
}

// Minutes east of UTC of an ISO 8601 zone suffix ("", "Z", "+02", "-05:00", "+0530").
int zone_offset_minutes(const std::string& zone, const std::string& text,
                        const std::string& source) {
  if (zone.empty() || zone == "Z") return 0;
  if (zone[0] != '+' && zone[0] != '-') bad_date(text, source, "has an unreadable time zone");
  const int hours = digits_at(zone, 1, 2);
  int minutes = 0;
  if (zone.size() == 6 && zone[3] == ':') {
    minutes = digits_at(zone, 4, 2);
  } else if (zone.size() == 5) {
    minutes = digits_at(zone, 3, 2);
  } else if (zone.size() != 3) {
    bad_date(text, source, "has an unreadable time zone");
  }
  if (hours < 0 || minutes < 0 || hours > 23 || minutes > 59)
    bad_date(text, source, "has an unreadable time zone");
  return (zone[0] == '-' ? -1 : 1) * (hours * 60 + minutes);
}

// "YYYY-MM-DD" + optional "THH:MM[:SS[.fff]]" + optional zone.
CalendarDate parse_iso(const std::string& text, const std::string& source) {
  const int y = digits_at(text, 0, 4), m = digits_at(text, 5, 2), d = digits_at(text, 8, 2);
  if (y < 0 || m < 0 || d < 0 || text[7] != '-') bad_date(text, source, "is not ISO 8601");
  const chr::sys_days day = valid_day(y, m, d, text, source);
  if (text.size() == 10) return to_calendar(day);
  if (text[10] != 'T' && text[10] != ' ') bad_date(text, source, "is not ISO 8601");
  const int hh = digits_at(text, 11, 2), mm = digits_at(text, 14, 2);
  if (hh < 0 || mm < 0 || text.size() < 16 || text[13] != ':' || hh > 24 || mm > 59)
    bad_date(text, source, "has an unreadable time of day");
  std::size_t pos = 16;
  if (pos < text.size() && text[pos] == ':') {
    if (digits_at(text, pos + 1, 2) < 0) bad_date(text, source, "has unreadable seconds");
    pos += 3;
    if (pos < text.size() && text[pos] == '.') {
      ++pos;
      while (pos < text.size() && std::isdigit(static_cast<unsigned char>(text[pos]))) ++pos;
    }
  }
  const int utc_minutes = hh * 60 + mm - zone_offset_minutes(text.substr(pos), text, source);
  const int day_shift = utc_minutes < 0 ? -1 : utc_minutes / 1440;
  return to_calendar(day + chr::days{day_shift});
}

// "YYYY:MM:DD HH:MM:SS", the TIFF 6.0 DateTime field.
CalendarDate parse_tiff(const std::string& text, const std::string& source) {
  const int y = digits_at(text, 0, 4), m = digits_at(text, 5, 2), d = digits_at(text, 8, 2);
  if (y < 0 || m < 0 || d < 0 || text[7] != ':') bad_date(text, source, "is not a TIFF DateTime");
  return to_calendar(valid_day(y, m, d, text, source));
}

// "CCYYMMDDhhmmss", NITF 2.1 IDATIM.
CalendarDate parse_nitf(const std::string& text, const std::string& source) {
  const int y = digits_at(text, 0, 4), m = digits_at(text, 4, 2), d = digits_at(text, 6, 2);
  if (y < 0 || m < 0 || d < 0) bad_date(text, source, "is not a NITF date");
  return to_calendar(valid_day(y, m, d, text, source));
}

std::string trimmed(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n\"");
  if (first == std::string::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r\n\"") - first + 1);
}

// The first `firstLineTime = <ISO 8601>;` of a DigitalGlobe IMD (docs/design/evaluation.md §2.1).
std::optional<AcquisitionDate> date_from_imd(const fs::path& imd) {
  static const std::regex key(R"(firstLineTime\s*=\s*([^;\s]+)\s*;)");
  const std::string text = io::read_file(imd);
  std::smatch found;
  if (!std::regex_search(text, found, key)) return std::nullopt;
  const std::string source = imd.string() + " firstLineTime";
  return AcquisitionDate{parse_acquisition_date(found[1].str(), source),
                         imd.filename().string() + " firstLineTime"};
}

std::optional<fs::path> imd_beside(const fs::path& image) {
  for (const char* extension : {".IMD", ".imd"}) {
    fs::path candidate = image;
    candidate.replace_extension(extension);
    if (fs::is_regular_file(candidate)) return candidate;
  }
  return std::nullopt;
}

std::optional<AcquisitionDate> date_from_metadata(const fs::path& image) {
  const io::RasterInfo info = io::raster_info(image, {""});
  const auto domain = info.metadata.find("");
  if (domain == info.metadata.end()) return std::nullopt;
  for (const char* key : {"NITF_IDATIM", "TIFFTAG_DATETIME"}) {
    const auto value = domain->second.find(key);
    if (value == domain->second.end() || trimmed(value->second).empty()) continue;
    return AcquisitionDate{
        parse_acquisition_date(trimmed(value->second), image.string() + " " + key), key};
  }
  return std::nullopt;
}

std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream in(line);
  std::string field;
  while (std::getline(in, field, ',')) fields.push_back(trimmed(field));
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

}  // namespace

std::string to_iso(const CalendarDate& date) {
  char text[16];
  std::snprintf(text, sizeof text, "%04d-%02d-%02d", date.year, date.month, date.day);
  return text;
}

CalendarDate parse_acquisition_date(const std::string& raw, const std::string& source) {
  const std::string text = trimmed(raw);
  if (text.size() >= 10 && text[4] == '-') return parse_iso(text, source);
  if (text.size() >= 10 && text[4] == ':') return parse_tiff(text, source);
  if (text.size() == 14 && digits_at(text, 0, 8) >= 0) return parse_nitf(text, source);
  bad_date(text, source, "has an unknown format");
}

int day_of_year_ignoring_leap(const CalendarDate& date) {
  const int day = (date.month == 2 && date.day == 29) ? 28 : date.day;
  const chr::sys_days d = chr::year{2001} / chr::month{static_cast<unsigned>(date.month)} /
                          chr::day{static_cast<unsigned>(day)};
  const chr::sys_days first = chr::year{2001} / chr::January / chr::day{1};
  return static_cast<int>((d - first).count()) + 1;
}

int circular_day_distance(const CalendarDate& a, const CalendarDate& b) {
  const int diff = std::abs(day_of_year_ignoring_leap(a) - day_of_year_ignoring_leap(b));
  return std::min(diff, 365 - diff);
}

std::optional<AcquisitionDate> acquisition_date_from_image(const fs::path& image) {
  if (const std::optional<fs::path> imd = imd_beside(image))
    if (std::optional<AcquisitionDate> found = date_from_imd(*imd)) return found;
  return date_from_metadata(image);
}

DateTable DateTable::read_csv(const fs::path& path) {
  DateTable table;
  table.path_ = path;
  std::istringstream in(io::read_file(path));
  std::string line;
  int number = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++number;
    if (trimmed(line).empty()) continue;
    const std::vector<std::string> fields = csv_fields(line);
    if (!header_seen) {
      if (fields.size() != 2 || fields[0] != "image" || fields[1] != "datetime")
        throw_input_error(path.string(), ":", number,
                          ": expected the header 'image,datetime', got '", trimmed(line), "'");
      header_seen = true;
      continue;
    }
    if (fields.size() != 2 || fields[0].empty())
      throw_input_error(path.string(), ":", number, ": expected 'image,datetime', got '",
                        trimmed(line), "'");
    for (const Row& row : table.rows_)
      if (row.image == fields[0])
        throw_input_error(path.string(), ":", number, ": image '", fields[0], "' is listed twice");
    table.rows_.push_back(
        {fields[0], parse_acquisition_date(fields[1], cat(path.string(), ":", number))});
  }
  if (!header_seen)
    throw_input_error(path.string(), ": empty (expected the header 'image,datetime')");
  return table;
}

std::optional<AcquisitionDate> DateTable::find(const fs::path& image) const {
  const std::string source = path_.filename().string();
  using Key = std::string (*)(const fs::path&);
  const Key keys[] = {[](const fs::path& p) { return p.lexically_normal().string(); },
                      [](const fs::path& p) { return p.filename().string(); },
                      [](const fs::path& p) { return p.stem().string(); }};
  for (const Key key : keys) {
    const Row* found = nullptr;
    for (const Row& row : rows_) {
      if (key(row.image) != key(image)) continue;
      if (found)
        throw_input_error(path_.string(), ": rows '", found->image, "' and '", row.image,
                          "' both match image ", image.string(), "; write the image's path");
      found = &row;
    }
    if (found) return AcquisitionDate{found->date, source};
  }
  return std::nullopt;
}

}  // namespace diastereo::io
