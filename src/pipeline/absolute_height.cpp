// What a run's heights rest on (docs/design/absolute-heights.md §4): a reference DEM, with the
// offsets it found and how they were removed, or the RPCs alone.

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "diastereo/match/dates.hpp"
#include "diastereo/pipeline/images.hpp"
#include "diastereo/rpc/summary.hpp"
#include "diastereo/pipeline/survey.hpp"

namespace diastereo::pipeline {
namespace {

using nlohmann::json;

// Days since 1970-01-01 of a calendar date (the proleptic Gregorian calendar).
long days_from_civil(const match::CalendarDate& d) {
  const int y = d.year - (d.month <= 2);
  const int era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (d.month + (d.month > 2 ? -3 : 9)) + 2) / 5 + d.day - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097L + static_cast<long>(doe) - 719468L;
}

std::optional<match::CalendarDate> date_if_known(const ImageEntry& e) {
  try {
    if (!e.date.empty()) return match::parse_acquisition_date(e.date, "date");
    if (const auto found = match::acquisition_date_from_image(e.image)) return found->date;
  } catch (const Error&) {
  }
  return std::nullopt;
}

}  // namespace

std::string check_dem_covers(const Config& c) {
  if (c.dem.empty()) return "";
  const SceneImages images(c);
  const Tile roi = images.roi_in(0);
  const io::ReferenceDem dem = rpc::dem_under(
      c.dem, images.rpc(0), Box{double(roi.x), double(roi.y), double(roi.w), double(roi.h)});
  if (dem.coverage() >= 0.999) return "";
  return cat(c.dem.file.string(), ": the DEM covers only ", std::round(1000 * dem.coverage()) / 10,
             " % of the ROI's ground; heights are checked and anchored on that part only");
}

std::string unchecked_heights_warning(const Config& c) {
  if (!c.dem.empty() || c.images.size() != 2) return "";
  const auto a = date_if_known(c.images[0]), b = date_if_known(c.images[1]);
  if (!a || !b) return "";
  const long days = std::labs(days_from_civil(*a) - days_from_civil(*b));
  if (days <= 1) return "";
  return cat("absolute heights unchecked: the two images are ", days,
             " days apart (", match::to_iso(*a), ", ", match::to_iso(*b),
             "), so each carries its own pointing error and the DSM may be metres off; give a "
             "reference DEM (\"dem\") to check and anchor it");
}

json absolute_height(const Plan& plan, const json& surveys) {
  const Config& c = plan.config;
  if (c.dem.empty())
    return {{"basis", "relative"},
            {"note", "no reference DEM: the heights carry the RPCs' pointing error"},
            {"warning", [&] {
               const std::string w = unchecked_heights_warning(c);
               return w.empty() ? json(nullptr) : json(w);
             }()}};
  const bool offsets_at_merge = c.dem_anchoring && !c.bundle_adjusted;
  json pairs = json::array();
  std::vector<double> residuals;
  for (const json& s : surveys) {
    const json& check = s.value("dem_check", json());
    json entry = {{"pair", s.at("pair")}, {"dem_check", check}};
    if (check.is_object() && check.value("matches", 0) > 0) {
      const double median = check.at("median_m").get<double>();
      entry["offset_removed_at_merge_m"] = offsets_at_merge ? median : 0.0;
      residuals.push_back(offsets_at_merge ? 0.0 : median);
    }
    pairs.push_back(entry);
  }
  double spread = 0;
  if (!residuals.empty())
    spread = *std::max_element(residuals.begin(), residuals.end()) -
             *std::min_element(residuals.begin(), residuals.end());
  return {{"basis", c.dem_anchoring ? "dem" : "dem (checked, not anchored)"},
          {"dem", c.dem.file.string()},
          {"dem_vertical", c.dem.vertical.empty() ? json(nullptr) : json(c.dem.vertical)},
          {"anchoring", !c.dem_anchoring       ? "off"
                        : c.bundle_adjusted     ? "bundle adjustment (DEM height gauge)"
                                                : "one vertical offset per pair at the merge"},
          {"tolerance_m", c.dem_tolerance()},
          {"pairs", pairs},
          {"residual_spread_m", spread}};
}

}  // namespace diastereo::pipeline
