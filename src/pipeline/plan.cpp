#include "diastereo/pipeline/plan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/dates.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/pipeline/images.hpp"
#include "diastereo/triangulate/heights.hpp"

namespace diastereo::pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::vector<int> axis_tiles(int start, int length, int size, std::vector<int>& lengths) {
  const int first = std::min(length, size);
  const int n = std::max(1, static_cast<int>(std::lround(double(length) / first)));
  const int step = (length + n - 1) / n;
  std::vector<int> starts;
  for (int s = start; s < start + length; s += step) {
    starts.push_back(s);
    lengths.push_back(std::min(step, start + length - s));
  }
  return starts;
}

io::CalendarDate date_of(const Config& c, int i) {
  const ImageEntry& e = c.images[i];
  if (!e.date.empty())
    return io::parse_acquisition_date(e.date,
                                      c.source + ": /images/" + std::to_string(i) + "/date");
  const auto found = io::acquisition_date_from_image(e.image);
  if (!found)
    throw_input_error(c.source, ": pairs \"", c.pairs, "\" needs dates: image ", i, " (",
                      e.image.string(), ") has none; add \"date\" to /images/", i);
  return found->date;
}

std::string unit_dir(int left, int right, const Tile& t) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "/tile_y%06d_x%06d", t.y, t.x);
  return pair_dir(left, right) + buffer;
}

json unit_json(const Unit& u) {
  return {{"index", u.index},
          {"left", u.left},
          {"right", u.right},
          {"tile", {u.tile.x, u.tile.y, u.tile.w, u.tile.h}},
          {"dir", u.dir}};
}

}  // namespace

std::string pair_dir(int left, int right) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "pairs/%02d_%02d", left, right);
  return buffer;
}

// FNV-1a, 64 bits: stable across runs, platforms and compilers (std::hash is not).
std::string stable_hash(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(h));
  return buffer;
}

std::vector<Tile> tile_region(const Tile& region, int size) {
  std::vector<int> widths, heights;
  const std::vector<int> xs = axis_tiles(region.x, region.w, size, widths);
  const std::vector<int> ys = axis_tiles(region.y, region.h, size, heights);
  std::vector<Tile> tiles;
  for (std::size_t j = 0; j < ys.size(); ++j)
    for (std::size_t i = 0; i < xs.size(); ++i)
      tiles.push_back({xs[i], ys[j], widths[i], heights[j]});
  return tiles;
}

// A pair chosen by a rule ("all", "synchronic", "diachronic") has its left image by path, not
// by place in the list: the same images listed in another order then give the same pairs, each
// rectified and matched the same way (docs/design/absolute-heights.md §3).
std::array<int, 2> oriented(const Config& c, int i, int j) {
  const auto key = [&](int k) {
    return std::pair{fs::absolute(c.images[k].image).lexically_normal().string(),
                     c.images[k].rpc.string()};
  };
  return key(j) < key(i) ? std::array{j, i} : std::array{i, j};
}

std::vector<std::array<int, 2>> select_pairs(const Config& c) {
  const int n = static_cast<int>(c.images.size());
  std::vector<std::array<int, 2>> pairs;
  if (c.pairs == "list") return c.pair_list;
  if (c.pairs == "reference") {
    for (int i = 1; i < n; ++i) pairs.push_back({0, i});
    return pairs;
  }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      if (c.pairs == "all") {
        pairs.push_back(oriented(c, i, j));
        continue;
      }
      const bool synchronic =
          io::circular_day_distance(date_of(c, i), date_of(c, j)) <= c.synchronic_days;
      if (synchronic == (c.pairs == "synchronic")) pairs.push_back(oriented(c, i, j));
    }
  if (pairs.empty())
    throw_input_error(c.source, ": no pair of the images is ", c.pairs, " (", c.synchronic_days,
                      " days apart at most in the season)");
  return pairs;
}

Plan make_plan(const Config& config) {
  Plan plan{config, select_pairs(config), {}};
  const SceneImages images(config);
  // Every mask opened and placed once here, so that a bad one stops the run before any work
  // (exit 3) rather than failing every unit that reads its image.
  for (int i = 0; i < static_cast<int>(config.images.size()); ++i) image_masks(config, images, i);
  for (const mask::MaskFile& m : config.dsm.raster.masks)
    if (!fs::is_regular_file(m.file))
      throw_input_error(config.source, ": /dsm/masks: ", m.file.string(), ": mask file not found");
  if (plan.config.dsm.raster.t_srs_epsg == 0) {  // one CRS for every unit, resolved once
    const Tile r = images.roi_in(0);
    plan.config.dsm.raster.t_srs_epsg = triangulate::default_epsg(
        images.rpc(0), {double(r.x), double(r.y), double(r.w), double(r.h)});
  }
  for (const auto& [left, right] : plan.pairs) {
    const Tile region = images.roi_in(left);
    for (const Tile& t : tile_region(region, config.tiles.size)) {
      if (!images.right_sees(left, right, t)) continue;
      Unit u{static_cast<int>(plan.units.size()), left, right, t, unit_dir(left, right, t)};
      plan.units.push_back(u);
    }
  }
  if (plan.units.empty())
    throw_input_error(config.source,
                      ": no tile of the ROI is seen by both images of any pair: the images "
                      "do not overlap there, or an RPC is wrong (compare `rpc-info --footprint "
                      "0` of each image)");
  return plan;
}

json mask_digests(const Config& config, int image) {
  json digests = json::array();
  for (const mask::MaskFile& m : config.images[image].masks)
    digests.push_back(fs::is_regular_file(m.file) ? json(io::sha256_file(m.file)) : json());
  return digests;
}

std::string unit_fingerprint(const Plan& plan, const Unit& unit) {
  json c = to_json(plan.config);
  for (const char* key : {"output", "threads", "parallel_units", "dsm", "pairs", "schema"})
    c.erase(key);
  const json& img = c["images"];
  // An RPC file is named by its path; its content counts too, so that a corrected RPC (a
  // bundle adjustment run again, an edited sidecar) recomputes the units that read it.
  auto rpc_digest = [&](int image) {
    const fs::path& rpc = plan.config.images[image].rpc;
    return rpc.empty() || !fs::exists(rpc) ? json(nullptr) : json(io::sha256_file(rpc));
  };
  const json subject = {
      {"unit", unit_json(unit)},
      {"left", img[unit.left]},
      {"right", img[unit.right]},
      {"rpc_sha256", {rpc_digest(unit.left), rpc_digest(unit.right)}},
      {"mask_sha256",
       {mask_digests(plan.config, unit.left), mask_digests(plan.config, unit.right)}},
      {"config", c},
      {"epsg", plan.config.dsm.raster.t_srs_epsg}};
  return stable_hash(subject.dump());
}

json to_json(const Plan& plan) {
  json pairs = json::array(), units = json::array();
  for (const auto& p : plan.pairs) pairs.push_back({p[0], p[1]});
  for (const Unit& u : plan.units) {
    json j = unit_json(u);
    j["fingerprint"] = unit_fingerprint(plan, u);
    units.push_back(j);
  }
  return {{"config", to_json(plan.config)}, {"pairs", pairs}, {"units", units}};
}

void write_plan(const fs::path& path, const Plan& plan, const io::Provenance& provenance) {
  json doc = io::make_sidecar(kPlanKind, provenance, {{"config", plan.config.source}}, {});
  doc.update(to_json(plan));
  io::write_sidecar(path, doc);
}

Plan read_plan(const fs::path& path) {
  const json doc = io::read_sidecar(path, kPlanKind);
  Plan plan;
  plan.config = parse_config(io::sidecar_field<json>(doc, "/config", path), path.parent_path(),
                             path.string() + " /config");
  for (const json& p : io::sidecar_field<json>(doc, "/pairs", path))
    plan.pairs.push_back({p.at(0).get<int>(), p.at(1).get<int>()});
  const json units = io::sidecar_field<json>(doc, "/units", path);
  for (std::size_t i = 0; i < units.size(); ++i) {
    const std::string at = "/units/" + std::to_string(i);
    Unit u;
    u.index = io::sidecar_field<int>(doc, at + "/index", path);
    u.left = io::sidecar_field<int>(doc, at + "/left", path);
    u.right = io::sidecar_field<int>(doc, at + "/right", path);
    const auto t = io::sidecar_field<std::array<int, 4>>(doc, at + "/tile", path);
    u.tile = {t[0], t[1], t[2], t[3]};
    u.dir = io::sidecar_field<std::string>(doc, at + "/dir", path);
    if (u.index != static_cast<int>(i))
      throw_input_error(path.string(), ": ", at, "/index is ", u.index, ", expected ", i);
    plan.units.push_back(u);
  }
  return plan;
}

}  // namespace diastereo::pipeline
