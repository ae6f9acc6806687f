// report.html: the run at a glance for a person (docs/report.md). Everything is inline (the
// quicklook as a data: URI, the CSS in <style>), there is no script, and every text that comes
// from a file is escaped: the page opens the same from a mail attachment, an archive or a
// machine with no network.

#include <array>

#include "report_sections.hpp"
#include "report_text.hpp"

namespace diastereo::pipeline::report_detail {
namespace {

using nlohmann::json;

constexpr const char* kCss = R"(body{font:14px/1.4 sans-serif;margin:1.5em auto;max-width:1100px;
padding:0 1em;color:#111}
h1{font-size:1.6em}h2{border-bottom:1px solid #999;margin-top:1.6em}
table{border-collapse:collapse;margin:.5em 0 1em}
td,th{border:1px solid #bbb;padding:2px 6px;text-align:left;vertical-align:top}
th{background:#eee}table.kv th{width:14em}
.none{color:#555;font-style:italic}
.scroll{overflow-x:auto;max-width:100%}
table.tiles td:nth-child(2),table.tiles td:nth-child(3),table.tiles td:nth-child(4){white-space:nowrap}
.scroll td{min-width:3em;max-width:24em}
.alert{border:2px solid #d55e00;padding:.5em;background:#fff3ea}
img.dsm{max-width:100%;max-height:520px;border:1px solid #999;image-rendering:pixelated}
svg.tilemap{width:480px;max-width:100%;height:auto;display:block;margin:.5em 0}
svg.tilemap .footprint{fill:#f2f2f2;stroke:#333;stroke-width:1px;vector-effect:non-scaling-stroke}
svg.tilemap text{fill:#000;stroke:#fff;stroke-width:3px;paint-order:stroke;font-weight:bold;
font-family:sans-serif}
ul.legend{list-style:none;padding:0}ul.legend li{margin:2px 0}
.chip{display:inline-block;width:1.6em;height:1em;border:1px solid #000;margin-right:.4em;
vertical-align:middle}
)";

int count_status(const RunFolder& f, TileStatus status) {
  int n = 0;
  for (const ReportUnit& u : f.units) n += u.status == status;
  return n;
}

std::string summary(const RunFolder& f) {
  std::string html = "<p>" + std::to_string(f.units.size()) + " units over " +
                     std::to_string(f.pairs.size()) + " pair(s):";
  for (TileStatus s : {TileStatus::Ok, TileStatus::Retried, TileStatus::Failed, TileStatus::Reused,
                       TileStatus::NotRun})
    html += std::string(" ") + std::to_string(count_status(f, s)) + " " + to_string(s) +
            (s == TileStatus::NotRun ? "." : ",");
  html += "</p>\n";
  if (f.dsm.is_null()) {
    const json error = f.run.is_object() ? f.run.value("merge_error", json()) : json();
    const std::string why =
        error.is_string() ? error.get<std::string>() : std::string("no complete unit was merged");
    html += "<p class=\"alert\"><b>No DSM was written</b>: " + html_escape(why) + "</p>\n";
  } else if (count_status(f, TileStatus::Failed) > 0) {
    html +=
        "<p class=\"alert\">The DSM leaves out the failed tiles (their reasons are in the "
        "tile tables below).</p>\n";
  }
  return html;
}

std::string provenance(const RunFolder& f) {
  const json& doc = f.run.is_object() ? f.run : f.dsm;
  Rows rows = {{"output folder", f.name}};
  if (f.run.is_object())
    rows.emplace_back("config", f.run.value("inputs", json::object()).value("config", json()));
  else
    rows.emplace_back("run.json", "none: made from plan.json and the units' records (a batch run)");
  for (const char* key : {"created_utc", "tool_version", "command_line"})
    if (doc.is_object() && doc.contains(key)) rows.emplace_back(key, doc[key]);
  return key_value_table(rows);
}

std::string images_table(const RunFolder& f) {
  return json_table(f.config.value("images", json::array()), "no images in the config");
}

std::string dsm_section(const RunFolder& f) {
  if (f.dsm.is_null()) return "<p class=\"none\">No DSM: nothing to show.</p>\n";
  std::string html;
  if (!f.quicklook_png.empty())
    html += "<img class=\"dsm\" alt=\"DSM quicklook (dsm.png)\" src=\"data:image/png;base64," +
            base64(f.quicklook_png) + "\">\n";
  else
    html += "<p class=\"none\">no quicklook (dsm.png) in this folder</p>\n";
  const json& d = f.dsm;
  const json grid = d.value("grid", json::object());
  const json counts = d.value("counts", json::object());
  json files = json::array();
  const json products = d.value("files", json::object());
  for (const auto& [name, file] : products.items())
    if (file.is_string()) files.push_back(file);
  const Rows rows = {{"file", "dsm.tif"},
                     {"cells (width, height)", grid.value("size", json())},
                     {"resolution (m)", grid.value("resolution", json())},
                     {"CRS", d.value("crs", json())},
                     {"height range (m)", d.value("height_range_m", json())},
                     {"share of cells with a height", counts.value("filled_fraction", json())},
                     {"points in the grid", counts.value("points_in_grid", json())},
                     {"aggregation", d.value("aggregation", json())},
                     {"fusion of the pairs", d.value("fusion", json())},
                     {"pairs merged", d.value("pairs", json())},
                     {"files", files}};
  return html + key_value_table(rows);
}

// The pairs' offsets and agreement (run.json's pair_agreement, dsm.json's registration), the
// absolute-height check and the bundle adjustment.
std::string agreement_section(const RunFolder& f) {
  const json& run = f.run;
  json registration = run.is_object() ? run.value("pair_agreement", json()) : json();
  if (registration.is_null() && f.dsm.is_object())
    registration = f.dsm.value("registration", json());
  std::string html;
  if (registration.is_object()) {
    html += "<h3>Registration offsets</h3>\n" +
            json_table(registration.value("offsets", json()), "no offsets") +
            "<p>Offset added to all: " + cell_text(registration.value("offset_added_m", json())) +
            " m</p>\n<h3>Agreement before registration</h3>\n" +
            json_table(registration.value("agreement_before", json()), "none") +
            "<h3>Agreement after registration</h3>\n" +
            json_table(registration.value("agreement_after", json()), "none");
  } else {
    html += "<p class=\"none\">One pair (or no fusion): no pair agreement to show.</p>\n";
  }
  if (f.dsm.is_object() && f.dsm.value("dem_anchor", json()).is_object())
    html += "<h3>Anchoring to the DEM</h3>\n" +
            json_table(f.dsm["dem_anchor"].value("groups", json()), "none");
  for (const auto& [key, title] : std::array<std::array<const char*, 2>, 2>{
           {{"absolute_height", "Absolute height"}, {"bundle_adjustment", "Bundle adjustment"}}}) {
    const json part = run.is_object() ? run.value(key, json()) : json();
    if (part.is_object()) html += std::string("<h3>") + title + "</h3>\n" + key_value_table(part);
  }
  return html;
}

std::string surveys_section(const RunFolder& f) {
  if (!f.run.is_object()) return "<p class=\"none\">no run.json: the surveys are not listed</p>\n";
  return json_table(f.run.value("surveys", json()), "no surveys");
}

std::string masks_section(const RunFolder& f) {
  return json_table(f.run.is_object() ? f.run.value("masks", json()) : json(), "no masks");
}

std::string timings_section(const RunFolder& f) {
  if (!f.run.is_object()) return "<p class=\"none\">no run.json: no stage timings</p>\n";
  Rows rows;
  const json timings = f.run.value("timings_s", json::object());
  for (const char* stage : {"bundle_adjustment", "survey", "units", "merge", "total"})
    if (timings.contains(stage)) rows.emplace_back(std::string(stage) + " (s)", timings[stage]);
  const json summed = timings.value("stages_summed_over_units", json::object());
  for (const auto& [stage, seconds] : summed.items())
    rows.emplace_back(stage + ", summed over the units (s)", seconds);
  rows.emplace_back("peak memory (MiB)", f.run.value("peak_memory_mib", json()));
  return key_value_table(rows);
}

std::string section(const char* id, const char* title, const std::string& body) {
  return std::string("<h2 id=\"") + id + "\">" + title + "</h2>\n" + body;
}

}  // namespace

std::string report_page(const RunFolder& f) {
  std::string html = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  html += "<title>diastereo run report</title>\n<style>\n" + std::string(kCss) + status_css() +
          "</style>\n</head>\n<body>\n<h1>diastereo run report</h1>\n";
  html += summary(f) + provenance(f);
  html += section("inputs", "Images", images_table(f));
  html += section("dsm", "DSM", dsm_section(f));
  html += section("tiles", "Tiles", tile_maps(f));
  html += section("agreement", "Pair agreement and registration", agreement_section(f));
  html += section("surveys", "Surveys", surveys_section(f));
  html += section("masks", "Masks", masks_section(f));
  html += section("timings", "Stage timings", timings_section(f));
  html +=
      "<p class=\"none\">Made from this folder's files; <code>diastereo report "
      "FOLDER</code> makes it again.</p>\n</body>\n</html>\n";
  return html;
}

}  // namespace diastereo::pipeline::report_detail
