#include "diastereo/dsm/rasterize_dsm.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/dsm/anchor.hpp"
#include "diastereo/dsm/fuse.hpp"
#include "diastereo/dsm/options.hpp"
#include "diastereo/dsm/quicklook.hpp"
#include "diastereo/dsm/sources.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/raster.hpp"

namespace diastereo::dsm {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct SourceStats {
  std::size_t points = 0, invalid = 0, in_grid = 0;
};

struct GroupResult {
  ImageF dsm;
  Image<std::uint32_t> counts;
  std::optional<FusedDsm> fused;  // with fusion of two groups or more (its dsm moved out)
  json anchor = nullptr;          // with anchor_dem: each pass's offset to the DEM
};

// Each pass's DSM moved by its offset to the DEM (anchor.hpp); what was removed, for dsm.json.
json anchor_to_dem(const io::DemSource& source, const Grid& grid, std::vector<ImageF>& dsms) {
  const io::ReferenceDem dem = dem_over_grid(source, grid);
  const DemCells cells(grid, dem);
  json groups = json::array();
  for (std::size_t g = 0; g < dsms.size(); ++g) {
    const DemOffset o = cells.offset_of(dsms[g]);
    const bool enough = o.cells >= kMinAnchorCells;
    if (enough)
      for (float& v : dsms[g].values()) v = static_cast<float>(v - o.offset_m);
    json group = {{"group", g},
                  {"offset_removed_m", enough ? o.offset_m : 0.0},
                  {"dem_cells", o.cells},
                  {"mad_m", o.mad_m}};
    if (!enough)
      group["skipped"] = cat(o.cells, " DEM cells under this DSM, fewer than the ", kMinAnchorCells,
                             " an offset needs (it would be ", std::lround(o.offset_m * 10) / 10.0,
                             " m): none removed");
    groups.push_back(group);
  }
  return {{"dem", source.file.string()}, {"vertical", dem.vertical()}, {"groups", groups}};
}

struct OutputCrs {
  int epsg = 0;
  std::string crs;  // what PROJ and GDAL take
};

void check_job(const RasterizeJob& job) {
  if (job.groups.empty()) throw_usage_error("no point cloud given");
  for (const auto& group : job.groups)
    if (group.empty()) throw_usage_error("an empty group of point clouds (check the commas)");
  if (job.output.empty()) throw_usage_error("no output DSM given (-o)");
  if (job.bounds && !job.like.empty()) throw_usage_error("give bounds or like, not both");
  rasterize_options().validate(job);  // the format among them
  if (job.chunk_points == 0) throw_usage_error("the chunk size must be at least one point");
  check_options(job.accumulate);
  check_options(job.fusion);
}

std::vector<std::vector<CloudSource>> open_sources(const RasterizeJob& job) {
  if (job.crs_epsg > 0) check_epsg_known(job.crs_epsg, "--crs");
  std::vector<std::vector<CloudSource>> groups;
  for (const auto& group : job.groups) {
    groups.emplace_back();
    for (const fs::path& input : group) groups.back().push_back(open_source(input, job.crs_epsg));
  }
  return groups;
}

OutputCrs output_crs(const RasterizeJob& job, const std::optional<Grid>& like,
                     const CloudSource& first) {
  if (like) {
    if (job.t_srs_epsg > 0 && job.t_srs_epsg != like->epsg)
      throw_usage_error("epsg EPSG:", job.t_srs_epsg, " differs from the CRS of like ",
                        job.like.string(), "; leave epsg out (the like grid decides)");
    return {like->epsg, like->crs()};
  }
  if (job.t_srs_epsg > 0) {
    check_epsg_known(job.t_srs_epsg, "--t-srs");
    return {job.t_srs_epsg, "EPSG:" + std::to_string(job.t_srs_epsg)};
  }
  return {first.epsg, "EPSG:" + std::to_string(first.epsg)};
}

std::size_t total_points(const std::vector<std::vector<CloudSource>>& groups) {
  std::size_t total = 0;
  for (const auto& group : groups)
    for (const CloudSource& source : group) total += source.count;
  return total;
}

Grid make_grid(const RasterizeJob& job, const std::vector<std::vector<CloudSource>>& groups,
               const OutputCrs& crs, std::optional<Grid> like, ProgressCounter& progress) {
  if (like) return *like;
  if (job.bounds) return grid_for_box(*job.bounds, job.resolution, crs.epsg);
  Bounds bounds;
  for (const auto& group : groups)
    for (const CloudSource& source : group)
      stream_points(
          source, crs.epsg, crs.crs, job.chunk_points, [&](const std::vector<double>& xyz) {
            for (std::size_t i = 0; i + 2 < xyz.size(); i += 3)
              if (std::isfinite(xyz[i]) && std::isfinite(xyz[i + 1]) && std::isfinite(xyz[i + 2]))
                bounds.add(xyz[i], xyz[i + 1]);
            progress.advance(xyz.size() / 3);
          });
  if (bounds.empty())
    throw_input_error(groups[0][0].given.string(),
                      total_points(groups) > 1 ? " and the others" : "",
                      ": no point with finite x, y, z (", total_points(groups),
                      " points in all); no DSM written");
  return grid_for_points(bounds, job.resolution, crs.epsg);
}

void check_memory(const RasterizeJob& job, const Grid& grid,
                  const std::vector<std::vector<CloudSource>>& groups) {
  const double cells = static_cast<double>(grid.cells());
  double bytes = cells * bytes_per_cell(job.accumulate);
  std::size_t largest_group = 0;
  for (const auto& group : groups) {
    std::size_t points = 0;
    for (const CloudSource& source : group) points += source.count;
    largest_group =
        std::max(largest_group, job.fusion.method == Fusion::None ? total_points(groups) : points);
  }
  const double splat = std::pow(2.0 * job.accumulate.radius + 1, 2);
  bytes += static_cast<double>(largest_group) * splat * bytes_per_point(job.accumulate);
  if (job.fusion.method != Fusion::None) bytes += cells * (4.0 * groups.size() + 10.0);
  bytes += static_cast<double>(std::min(job.chunk_points, largest_group + 1)) * 64;
  const double mib = bytes / (1 << 20);
  if (mib > job.memory_limit_mb)
    throw_resource_error("rasterizing ", total_points(groups), " points onto ", grid.width, " x ",
                         grid.height, " cells needs about ", std::ceil(mib),
                         " MiB, above memory_limit_mb ", job.memory_limit_mb,
                         "; raise it, use a coarser --resolution or split the area with --bounds");
}

GroupResult rasterize_group(const RasterizeJob& job, const std::vector<const CloudSource*>& group,
                            const Grid& grid, const OutputCrs& crs, std::vector<SourceStats>& stats,
                            std::size_t first_stat, ProgressCounter& progress) {
  Accumulator accumulator(grid, job.accumulate);
  for (std::size_t k = 0; k < group.size(); ++k) {
    SourceStats& s = stats[first_stat + k];
    stream_points(*group[k], crs.epsg, crs.crs, job.chunk_points,
                  [&](const std::vector<double>& xyz) {
                    const std::size_t n = xyz.size() / 3;
                    s.points += n;
                    for (std::size_t i = 0; i < n; ++i)
                      if (!std::isfinite(xyz[3 * i]) || !std::isfinite(xyz[3 * i + 1]) ||
                          !std::isfinite(xyz[3 * i + 2]))
                        ++s.invalid;
                    s.in_grid += accumulator.add(xyz);
                    progress.advance(n);
                  });
  }
  GroupResult result;
  result.dsm = accumulator.finish();
  result.counts = accumulator.counts();
  return result;
}

GroupResult rasterize_all(const RasterizeJob& job,
                          const std::vector<std::vector<CloudSource>>& groups, const Grid& grid,
                          const OutputCrs& crs, std::vector<SourceStats>& stats,
                          ProgressCounter& progress) {
  std::vector<std::vector<const CloudSource*>> passes(
      job.fusion.method == Fusion::None ? 1 : groups.size());
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (const CloudSource& source : groups[g])
      passes[job.fusion.method == Fusion::None ? 0 : g].push_back(&source);
  std::vector<ImageF> dsms;
  GroupResult total;
  total.counts = Image<std::uint32_t>(grid.width, grid.height, 1, 0);
  std::size_t first_stat = 0;
  for (const auto& pass : passes) {
    GroupResult one = rasterize_group(job, pass, grid, crs, stats, first_stat, progress);
    first_stat += pass.size();
    for (std::size_t i = 0; i < one.counts.size(); ++i)
      total.counts.values()[i] += one.counts.values()[i];
    dsms.push_back(std::move(one.dsm));
  }
  if (!job.anchor_dem.empty()) total.anchor = anchor_to_dem(job.anchor_dem, grid, dsms);
  if (dsms.size() == 1) {
    total.dsm = std::move(dsms[0]);
    return total;
  }
  total.fused = fuse_pairs(std::move(dsms), job.fusion);
  total.dsm = std::move(total.fused->dsm);
  return total;
}

json source_json(const fs::path& sidecar, const CloudSource& source, const SourceStats& s,
                 std::size_t group, int target_epsg) {
  return {{"file", io::path_for_sidecar(sidecar, fs::absolute(source.given))},
          {"ply", io::path_for_sidecar(sidecar, fs::absolute(source.ply))},
          {"group", group},
          {"epsg", source.epsg},
          {"crs_from_option", source.crs_from_option},
          {"transformed", source.epsg != target_epsg},
          {"points", s.points},
          {"invalid_points", s.invalid},
          {"points_in_grid", s.in_grid},
          {"points_outside", s.points - s.invalid - s.in_grid}};
}

json agreement_json(const std::vector<Agreement>& list) {
  json out = json::array();
  auto number = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  for (const Agreement& a : list)
    out.push_back({{"pairs", {a.a, a.b}},
                   {"common_cells", a.common_cells},
                   {"median_m", number(a.median_m)},
                   {"median_abs_m", number(a.median_abs_m)},
                   {"p90_abs_m", number(a.p90_abs_m)}});
  return out;
}

// Per pair its offset, and the pairwise agreement before and after removing the offsets: what
// tells a user whether the pairs' RPCs agree (docs/rasterize-dsm.md).
json registration_json(const FusedDsm& fused) {
  json offsets = json::array();
  for (std::size_t g = 0; g < fused.offsets.size(); ++g)
    offsets.push_back({{"group", g},
                       {"offset_m", fused.offsets[g].offset_m},
                       {"common_cells", fused.offsets[g].common_cells},
                       {"registered", fused.offsets[g].registered}});
  return {{"offsets", offsets},
          {"offset_added_m", fused.offset_added_m},
          {"agreement_before", agreement_json(fused.before)},
          {"agreement_after", agreement_json(fused.after)}};
}

// The table's options as they ran (dsm/options.hpp), with the grid they gave and the settings
// the table does not hold.
// The cells the masks cover become NaN in the DSM and the spread (the counts keep what was
// measured there). Returns how many had a height.
std::size_t blank_masked_cells(const std::vector<mask::MaskFile>& masks, const Grid& grid,
                               GroupResult& result) {
  if (masks.empty()) return 0;
  mask::Placement placement;
  placement.grid = mask::GridPlacement{grid.geotransform(), grid.crs()};
  const mask::ImageMask m(masks, {grid.width, grid.height}, placement);
  const ImageU8 excluded = m.excluded(Window{0, 0, grid.width, grid.height});
  std::size_t count = 0;
  for (std::size_t i = 0; i < excluded.size(); ++i) {
    if (!excluded.data()[i]) continue;
    count += std::isfinite(result.dsm.data()[i]);
    result.dsm.data()[i] = NAN;
    if (result.fused && !result.fused->spread.empty()) result.fused->spread.data()[i] = NAN;
  }
  return count;
}

json params_json(const RasterizeJob& job, const Grid& grid, int threads) {
  json params = rasterize_options().params(job);
  params["resolution"] = {grid.dx, grid.dy};
  params["grid_from"] = !job.like.empty() ? "like" : job.bounds ? "bounds" : "points";
  params["anchor_dem"] =
      job.anchor_dem.empty() ? json(nullptr) : json(job.anchor_dem.file.string());
  params["crs"] = job.crs_epsg > 0 ? json(job.crs_epsg) : json(nullptr);
  params["t_srs"] = job.t_srs_epsg > 0 ? json(job.t_srs_epsg) : json(nullptr);
  params["chunk_points"] = job.chunk_points;
  params["threads"] = threads;
  params["masks"] = mask::to_json(job.masks);
  return params;
}

void write_outputs(const RasterizeJob& job, const Grid& grid, const GroupResult& result) {
  io::WriteOptions options;
  options.geotransform = grid.geotransform();
  options.crs = grid.crs();
  options.use(job.raster_format);
  options.band_descriptions = {"height above the WGS84 ellipsoid (m), " +
                               std::string(to_string(job.accumulate.aggregation)) + " per cell"};
  io::write_raster(job.output, result.dsm, options);
  if (!job.count.empty()) {
    options.band_descriptions = {"points per cell"};
    io::write_raster(job.count, result.counts, options);
  }
  if (result.fused && !job.pair_count.empty()) {
    options.band_descriptions = {"pairs with a height per cell"};
    io::write_raster(job.pair_count, result.fused->pairs, options);
  }
  if (result.fused && !job.spread.empty()) {
    options.band_descriptions = {"spread of the pairs' registered heights (max - min, m)"};
    io::write_raster(job.spread, result.fused->spread, options);
  }
  if (!job.quicklook.empty()) write_quicklook(job.quicklook, result.dsm, grid);
}

}  // namespace

json run_rasterize_dsm(const RasterizeJob& job, const io::Provenance& provenance,
                       const Execution& execution) {
  const auto start = std::chrono::steady_clock::now();
  check_job(job);
  std::vector<fs::path> clouds;
  for (const auto& group : job.groups) clouds.insert(clouds.end(), group.begin(), group.end());
  clouds.push_back(job.like);
  io::refuse_output_over_inputs({job.output, job.count, job.quicklook, job.pair_count, job.spread},
                                clouds);
  const std::vector<std::vector<CloudSource>> groups = open_sources(job);
  const std::optional<Grid> like =
      job.like.empty() ? std::nullopt : std::optional(grid_like(job.like));
  const OutputCrs crs = output_crs(job, like, groups[0][0]);
  const std::size_t points = total_points(groups);
  const bool bounds_pass = !like && !job.bounds;
  ProgressCounter progress(execution.progress_sink(), points * (bounds_pass ? 2 : 1) + 1,
                           "rasterizing");
  Grid grid = make_grid(job, groups, crs, like, progress);
  check_memory(job, grid, groups);

  std::vector<SourceStats> stats;
  for (const auto& group : groups) stats.resize(stats.size() + group.size());
  GroupResult result = rasterize_all(job, groups, grid, crs, stats, progress);
  const std::size_t filled = fill_small_holes(result.dsm, job.fill_holes);
  const std::size_t masked = blank_masked_cells(job.masks, grid, result);

  std::size_t cells_with_data = 0;
  float lowest = std::numeric_limits<float>::infinity(), highest = -lowest;
  for (float v : result.dsm.values())
    if (std::isfinite(v))
      ++cells_with_data, lowest = std::min(lowest, v), highest = std::max(highest, v);
  if (cells_with_data == 0)
    throw_input_error(groups[0][0].given.string(), points > 1 ? " and the other clouds" : "",
                      ": no valid point falls inside the DSM grid [", grid.x_min, ", ",
                      grid.y_min(), ", ", grid.x_max(), ", ", grid.y_max, "] (",
                      grid.crs().substr(0, 20), "); no DSM written");

  if (!job.output.parent_path().empty()) fs::create_directories(job.output.parent_path());
  write_outputs(job, grid, result);

  const fs::path sidecar = io::sidecar_path_for(job.output);
  json inputs = {{"clouds", json::array()}};
  json sources = json::array();
  std::size_t k = 0, invalid = 0, in_grid = 0;
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (const CloudSource& source : groups[g]) {
      inputs["clouds"].push_back(io::path_for_sidecar(sidecar, fs::absolute(source.given)));
      sources.push_back(source_json(sidecar, source, stats[k], g, crs.epsg));
      invalid += stats[k].invalid, in_grid += stats[k].in_grid, ++k;
    }
  if (!job.like.empty()) inputs["like"] = io::path_for_sidecar(sidecar, fs::absolute(job.like));
  json doc = io::make_sidecar(kDsmKind, provenance, inputs,
                              params_json(job, grid, execution.resolved_threads()));
  doc["grid"] = grid_json(grid);
  doc["crs"] = crs.epsg > 0 ? json("EPSG:" + std::to_string(crs.epsg)) : json(grid.crs_wkt);
  doc["epsg"] = crs.epsg;
  doc["aggregation"] = to_string(job.accumulate.aggregation);
  doc["fusion"] = to_string(result.fused ? job.fusion.method : Fusion::None);
  if (result.fused) doc["registration"] = registration_json(*result.fused);
  doc["dem_anchor"] = result.anchor;
  doc["pairs"] = groups.size();
  doc["sources"] = sources;
  doc["counts"] = {{"points", points},
                   {"invalid_points", invalid},
                   {"points_in_grid", in_grid},
                   {"cells", grid.cells()},
                   {"cells_with_data", cells_with_data},
                   {"filled_fraction", double(cells_with_data) / double(grid.cells())},
                   {"hole_cells_filled", filled},
                   {"masked_cells", masked}};
  doc["height_range_m"] = {lowest, highest};
  json files = {{"dsm", io::path_for_sidecar(sidecar, fs::absolute(job.output))}};
  auto optional_file = [&](const fs::path& path, bool written) {
    return path.empty() || !written ? json(nullptr)
                                    : json(io::path_for_sidecar(sidecar, fs::absolute(path)));
  };
  files["count"] = optional_file(job.count, true);
  files["pair_count"] = optional_file(job.pair_count, result.fused.has_value());
  files["spread"] = optional_file(job.spread, result.fused.has_value());
  files["quicklook"] = optional_file(job.quicklook, true);
  doc["files"] = files;
  doc["timings_s"] = {
      {"total", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
  progress.advance(1);
  io::write_sidecar(sidecar, doc);
  return doc;
}

}  // namespace diastereo::dsm
