// What a run's heights rest on (docs/design/absolute-heights.md §4): a reference DEM, with the
// offsets it found and how they were removed, or the RPCs alone.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "diastereo/io/dates.hpp"
#include "diastereo/pipeline/diastereo.hpp"
#include "diastereo/pipeline/images.hpp"
#include "diastereo/pipeline/survey.hpp"
#include "diastereo/rpc/summary.hpp"

namespace diastereo::pipeline {
namespace {

using nlohmann::json;

// Days since 1970-01-01 of a calendar date (the proleptic Gregorian calendar).
long days_from_civil(const io::CalendarDate& d) {
  const int y = d.year - (d.month <= 2);
  const int era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (d.month + (d.month > 2 ? -3 : 9)) + 2) / 5 + d.day - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097L + static_cast<long>(doe) - 719468L;
}

std::optional<io::CalendarDate> date_if_known(const ImageEntry& e) {
  try {
    if (!e.date.empty()) return io::parse_acquisition_date(e.date, "date");
    if (const auto found = io::acquisition_date_from_image(e.image)) return found->date;
  } catch (const Error&) {
  }
  return std::nullopt;
}

}  // namespace

std::string check_dem_covers(const Config& c) {
  if (c.dem.empty()) return "";
  const SceneImages images(c);
  const Tile roi = images.roi_in(0);
  const rpc::RpcModel& model = images.rpc(0);
  const io::ReferenceDem dem =
      rpc::dem_under(c.dem, model, Box{double(roi.x), double(roi.y), double(roi.w), double(roi.h)});
  // The ROI's ground where it is: a lattice of its pixels localized at the DEM's middle height,
  // then again at the DEM's height found there (the RPC's whole altitude range would spread it
  // over kilometres of relief displacement).
  constexpr int kLattice = 16;
  int covered = 0;
  const double middle = 0.5 * (dem.range()[0] + dem.range()[1]);
  for (int j = 0; j < kLattice; ++j)
    for (int i = 0; i < kLattice; ++i) {
      const Point2 p{roi.x + roi.w * (i + 0.5) / kLattice, roi.y + roi.h * (j + 0.5) / kLattice};
      double h = middle;
      std::optional<double> found;
      for (int round = 0; round < 3; ++round) {
        const rpc::Localization g = rpc::localize(model, p, h);
        found = g.converged ? dem.height(g.lon, g.lat) : std::nullopt;
        if (!found) break;
        h = *found;
      }
      covered += found.has_value();
    }
  const double share = double(covered) / (kLattice * kLattice);
  if (covered == 0)
    throw_input_error(c.dem.file.string(), ": the DEM does not cover the ROI's ground");
  if (share >= 0.999) return "";
  return cat(c.dem.file.string(), ": the DEM covers only ", std::round(1000 * share) / 10,
             " % of the ROI's ground; heights are checked and anchored on that part only");
}

std::string unchecked_heights_warning(const Config& c) {
  if (!c.dem.empty() || c.images.size() != 2) return "";
  const auto a = date_if_known(c.images[0]), b = date_if_known(c.images[1]);
  if (!a || !b) return "";
  const long days = std::labs(days_from_civil(*a) - days_from_civil(*b));
  if (days <= 1) return "";
  return cat("absolute heights unchecked: the two images are ", days, " days apart (",
             io::to_iso(*a), ", ", io::to_iso(*b),
             "), so each carries its own pointing error and the DSM may be metres off; give a "
             "reference DEM (\"dem\") to check and anchor it");
}

// The pairs whose survey saw their RPCs disagree by more than kPointingWarningPx across the
// epipolar lines: the rectification and the triangulation take that part out, but an error of
// the same size along them is invisible to one pair and moves its heights.
constexpr double kPointingWarningPx = 2;

std::string one_decimal(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", v);
  return text;
}

std::string pointing_warning(const json& surveys) {
  std::string text;
  for (const json& s : surveys) {
    const double r = s.value("residual_median_px", 0.0);
    if (!(std::abs(r) > kPointingWarningPx)) continue;
    text += cat(text.empty() ? "" : "; ", "pair ", s["pair"][0].get<int>(), "-",
                s["pair"][1].get<int>(), ": the RPCs disagree by ", one_decimal(std::abs(r)),
                " px across the epipolar lines");
  }
  if (text.empty()) return "";
  return text +
         " (the pair survey); an error of that size along them would move the heights by "
         "metres: give a reference DEM (\"dem\") to check and anchor them, or three images "
         "or more to bundle-adjust";
}

// A pair the merge was to anchor onto the DEM but could not (too few DEM cells under its DSM),
// whose survey sees it off the DEM beyond the tolerance: nothing moved it there.
std::string unanchored_failure(const Config& c, const std::array<int, 2> pair, const json& entry) {
  if (!entry.contains("merge") || !entry["merge"].contains("skipped")) return "";
  const json& check = entry["survey_check"];
  if (!check.is_object() || !check.contains("median_m")) return "";
  const double off = check["median_m"].get<double>();
  if (std::abs(off) <= c.dem_tolerance()) return "";
  return cat("pair ", pair[0], "-", pair[1], ": its heights lie ", one_decimal(off),
             " m from the DEM (the survey's matches) and the merge could not anchor them (",
             entry["merge"]["skipped"].get<std::string>(),
             "): its DSM is that far off; give a DEM of finer cells, a larger ROI, or three "
             "images or more to bundle-adjust");
}

json absolute_height(const Plan& plan, const json& surveys, const MergeReport& merge) {
  const Config& c = plan.config;
  if (c.dem.empty()) {
    std::string w = unchecked_heights_warning(c);
    const std::string pointing = pointing_warning(surveys);
    if (!pointing.empty()) w += (w.empty() ? "" : "; ") + pointing;
    return {{"basis", "relative"},
            {"note", "no reference DEM: the heights carry the RPCs' pointing error"},
            {"warning", w.empty() ? json(nullptr) : json(w)}};
  }
  // The offsets the merge removed, by pair (dsm.json's dem_anchor, in the merge's pair order).
  std::map<std::array<int, 2>, json> removed;
  const json anchor = merge.dsm.is_object() ? merge.dsm.value("dem_anchor", json()) : json();
  if (anchor.is_object() && merge.pairs.size() == anchor.at("groups").size())
    for (std::size_t g = 0; g < merge.pairs.size(); ++g)
      removed[merge.pairs[g]] = anchor["groups"][g];
  json pairs = json::array(), failures = json::array();
  std::vector<double> offsets;
  for (const json& s : surveys) {
    const std::array<int, 2> pair = s.at("pair").get<std::array<int, 2>>();
    json entry = {{"pair", pair}, {"survey_check", s.value("dem_check", json())}};
    if (removed.count(pair)) {
      entry["merge"] = removed[pair];
      offsets.push_back(removed[pair].at("offset_removed_m").get<double>());
    }
    if (const std::string f = unanchored_failure(c, pair, entry); !f.empty()) failures.push_back(f);
    pairs.push_back(entry);
  }
  double spread = 0;
  if (!offsets.empty())
    spread = *std::max_element(offsets.begin(), offsets.end()) -
             *std::min_element(offsets.begin(), offsets.end());
  return {{"basis", c.dem_anchoring ? "dem" : "dem (checked, not anchored)"},
          {"dem", c.dem.file.string()},
          {"dem_vertical", c.dem.vertical.empty() ? json(nullptr) : json(c.dem.vertical)},
          {"anchoring", !c.dem_anchoring    ? "off"
                        : c.bundle_adjusted ? "bundle adjustment (DEM height gauge), then each "
                                              "pair's DSM onto the DEM at the merge"
                                            : "each pair's DSM onto the DEM at the merge"},
          {"tolerance_m", c.dem_tolerance()},
          {"pairs", pairs},
          {"failures", failures},
          {"warning", nullptr},
          {"offsets_removed_spread_m", spread}};
}

}  // namespace diastereo::pipeline
