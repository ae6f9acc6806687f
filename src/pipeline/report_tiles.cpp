// The tile maps of the run report. Colours are the Okabe-Ito palette (told apart with the
// common colour-vision deficiencies) and each status has its own fill pattern and its word in
// the tile too, so that no reader depends on the hue alone.

#include <algorithm>
#include <cstdio>

#include "report_sections.hpp"
#include "report_text.hpp"

namespace diastereo::pipeline::report_detail {
namespace {

struct StatusStyle {
  TileStatus status;
  const char* colour;
  const char* meaning;
};

constexpr StatusStyle kStyles[] = {
    {TileStatus::Ok, "#0072b2", "passed its checks at the first attempt"},
    {TileStatus::Retried, "#e69f00", "refused at the first attempt, passed with the pair's range"},
    {TileStatus::Failed, "#d55e00", "failed (not in the DSM): see its reason"},
    {TileStatus::Reused, "#56b4e9", "complete from an earlier run, reused"},
    {TileStatus::NotRun, "#bbbbbb", "no record: not run yet"},
};

// "not run" → "not-run": a CSS class and an SVG id part.
std::string slug(TileStatus status) {
  std::string text = to_string(status);
  std::replace(text.begin(), text.end(), ' ', '-');
  return text;
}

std::string number(double v) {
  return format_number(v);
}

// One pattern per status, in the map's own pixel units (`cell` px per repeat): hatching for
// retried, cross-hatching for failed, dots for reused, plain for ok.
std::string pattern_defs(const std::string& prefix, double cell) {
  const std::string c = number(cell), half = number(cell / 2), line = number(cell / 6);
  std::string defs = "<defs>\n";
  for (const StatusStyle& s : kStyles) {
    defs += "<pattern id=\"" + prefix + slug(s.status) +
            "\" patternUnits=\"userSpaceOnUse\" width=\"" + c + "\" height=\"" + c + "\">";
    defs += "<rect width=\"" + c + "\" height=\"" + c + "\" fill=\"" + s.colour + "\"/>";
    if (s.status == TileStatus::Retried || s.status == TileStatus::Failed)
      defs +=
          "<path d=\"M0 0L" + c + " " + c + "\" stroke=\"#000\" stroke-width=\"" + line + "\"/>";
    if (s.status == TileStatus::Failed)
      defs +=
          "<path d=\"M" + c + " 0L0 " + c + "\" stroke=\"#000\" stroke-width=\"" + line + "\"/>";
    if (s.status == TileStatus::Reused)
      defs += "<circle cx=\"" + half + "\" cy=\"" + half + "\" r=\"" + line + "\" fill=\"#000\"/>";
    defs += "</pattern>\n";
  }
  return defs + "</defs>\n";
}

// The tooltip: every fact of the table's row, one per line.
std::string tooltip(const ReportUnit& u) {
  std::string text =
      "unit " + std::to_string(u.index) + ": " + u.dir + "\nstatus: " + to_string(u.status);
  if (!u.range_source.empty()) text += "\naltitude range: " + u.range_source;
  if (!u.retry_reason.empty()) text += "\nretried because: " + u.retry_reason;
  if (!u.error.empty()) text += "\nfailure: " + u.error;
  return html_escape(text);
}

std::string tile_shape(const ReportUnit& u, const std::string& prefix) {
  const TileBox& t = u.tile;
  const double font = std::max(1.0, std::min(t.w, t.h) / 7.0);
  const std::string cx = number(t.x + t.w / 2.0), cy = number(t.y + t.h / 2.0);
  std::string g = "<g class=\"tile " + slug(u.status) + "\"><title>" + tooltip(u) + "</title>";
  g += "<rect x=\"" + std::to_string(t.x) + "\" y=\"" + std::to_string(t.y) + "\" width=\"" +
       std::to_string(t.w) + "\" height=\"" + std::to_string(t.h) + "\" fill=\"url(#" + prefix +
       slug(u.status) + ")\" stroke=\"#000\" stroke-width=\"1\" " +
       "vector-effect=\"non-scaling-stroke\"/>";
  g += "<text x=\"" + cx + "\" y=\"" + cy + "\" font-size=\"" + number(font) +
       "\" text-anchor=\"middle\" dominant-baseline=\"middle\">" + std::to_string(u.index) + " " +
       to_string(u.status) + "</text></g>\n";
  return g;
}

std::string pair_map(const RunFolder& f, const ReportPair& p, std::size_t k) {
  const std::string prefix = "p" + std::to_string(k) + "-";
  const int w = std::max(1, p.extent[0]), h = std::max(1, p.extent[1]);
  const std::string size = std::to_string(w) + " " + std::to_string(h);
  std::string svg = "<svg class=\"tilemap\" viewBox=\"0 0 " + size +
                    "\" role=\"img\" aria-label=\"tiles of pair " + std::to_string(p.left) + "-" +
                    std::to_string(p.right) + "\">\n";
  svg += pattern_defs(prefix, std::max(w, h) / 40.0);
  svg += "<rect class=\"footprint\" width=\"" + std::to_string(w) + "\" height=\"" +
         std::to_string(h) + "\"/>\n";
  for (const ReportUnit& u : f.units)
    if (u.left == p.left && u.right == p.right && u.tile.w > 0) svg += tile_shape(u, prefix);
  return svg + "</svg>\n";
}

std::string pair_table(const RunFolder& f, const ReportPair& p) {
  std::string html =
      "<table class=\"tiles\">\n<tr><th>unit</th><th>dir</th><th>tile x, y, w, h</th>"
      "<th>status</th><th>altitude range source</th><th>retry reason</th><th>failure</th>"
      "<th>seconds</th></tr>\n";
  for (const ReportUnit& u : f.units) {
    if (u.left != p.left || u.right != p.right) continue;
    const TileBox& t = u.tile;
    html += "<tr class=\"" + slug(u.status) + "\"><td>" + std::to_string(u.index) + "</td><td>" +
            html_escape(u.dir) + "</td><td>" + std::to_string(t.x) + ", " + std::to_string(t.y) +
            ", " + std::to_string(t.w) + ", " + std::to_string(t.h) +
            "</td><td><span class=\"chip " + slug(u.status) + "\"></span>" + to_string(u.status) +
            "</td><td>" + html_escape(u.range_source) + "</td><td>" + html_escape(u.retry_reason) +
            "</td><td>" + html_escape(u.error) + "</td><td>" +
            (u.seconds > 0 ? number(u.seconds) : std::string()) + "</td></tr>\n";
  }
  return html + "</table>\n";
}

std::string legend() {
  std::string html = "<ul class=\"legend\">\n";
  for (const StatusStyle& s : kStyles)
    html += std::string("<li><span class=\"chip ") + slug(s.status) + "\"></span><b>" +
            to_string(s.status) + "</b>: " + s.meaning + "</li>\n";
  return html + "</ul>\n";
}

std::string image_name(const RunFolder& f, int index) {
  const nlohmann::json images = f.config.value("images", nlohmann::json::array());
  if (index < 0 || index >= static_cast<int>(images.size()))
    return "image " + std::to_string(index);
  return "image " + std::to_string(index) + " (" +
         html_escape(images[index].value("image", std::string("?"))) + ")";
}

}  // namespace

std::string tile_maps(const RunFolder& f) {
  if (f.units.empty()) return "<p class=\"none\">no units in this folder's plan</p>\n";
  std::string html = legend();
  for (std::size_t k = 0; k < f.pairs.size(); ++k) {
    const ReportPair& p = f.pairs[k];
    html += "<h3>Pair " + std::to_string(p.left) + "&ndash;" + std::to_string(p.right) +
            "</h3>\n<p>Tiles in " + image_name(f, p.left) + ", against " + image_name(f, p.right) +
            ".</p>\n";
    html += pair_map(f, p, k) + pair_table(f, p);
  }
  return html;
}

// The CSS of the statuses (the legend's and the table's chips), kept beside the SVG patterns
// they mirror.
std::string status_css() {
  std::string css;
  for (const StatusStyle& s : kStyles) {
    const std::string c = s.colour;
    std::string fill = c;
    const std::string hatch = "repeating-linear-gradient(45deg,transparent 0 5px,#000 5px 6px)";
    const std::string back = "repeating-linear-gradient(-45deg,transparent 0 5px,#000 5px 6px)";
    if (s.status == TileStatus::Retried) fill = hatch + "," + c;
    if (s.status == TileStatus::Failed) fill = hatch + "," + back + "," + c;
    if (s.status == TileStatus::Reused)
      fill = "radial-gradient(#000 1.5px,transparent 2px) 0 0/6px 6px," + c;
    css += ".chip." + slug(s.status) + "{background:" + fill + "}\n";
  }
  return css;
}

}  // namespace diastereo::pipeline::report_detail
