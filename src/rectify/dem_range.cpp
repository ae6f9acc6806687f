#include "diastereo/rectify/dem_range.hpp"

#include <algorithm>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/core/statistics.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/rectify/survey.hpp"
#include "diastereo/rpc/summary.hpp"

namespace diastereo::rectify {
namespace {

using nlohmann::json;

}  // namespace

std::pair<double, double> dem_altitude_range(const io::DemSource& dem, const rpc::RpcModel& left,
                                             const Box& roi, double margin_m) {
  const io::ReferenceDem heights(dem, rpc::ground_box(left, roi));
  return {heights.range()[0] - margin_m, heights.range()[1] + margin_m};
}

DemCheck check_against_dem(const std::vector<SurveyMatch>& matches, const rpc::RpcModel& left,
                           const io::ReferenceDem& dem) {
  DemCheck out;
  out.dem = dem.file().string();
  out.vertical = dem.vertical();

  std::vector<double> d;
  for (const SurveyMatch& m : matches) {
    const rpc::Localization g = rpc::localize(left, m.left, m.h);
    if (!g.converged) continue;
    if (const auto h = dem.height(g.lon, g.lat)) d.push_back(m.h - *h);
  }
  out.count = static_cast<int>(d.size());
  out.coverage = matches.empty() ? 0.0 : double(d.size()) / double(matches.size());
  if (d.empty()) return out;
  out.median_m = median(d);
  out.mad_m = scaled_mad(d);
  return out;
}

json to_json(const DemCheck& c) {
  return {{"dem", c.dem},       {"vertical", c.vertical}, {"coverage", c.coverage},
          {"matches", c.count}, {"median_m", c.median_m}, {"mad_m", c.mad_m}};
}

DemCheck dem_check_from_json(const json& doc, const std::filesystem::path& file) {
  DemCheck c;
  c.dem = io::sidecar_field<std::string>(doc, "/dem", file);
  c.vertical = io::sidecar_field<std::string>(doc, "/vertical", file);
  c.coverage = io::sidecar_field<double>(doc, "/coverage", file);
  c.count = io::sidecar_field<int>(doc, "/matches", file);
  c.median_m = io::sidecar_field<double>(doc, "/median_m", file);
  c.mad_m = io::sidecar_field<double>(doc, "/mad_m", file);
  return c;
}

}  // namespace diastereo::rectify
