#include "diastereo/triangulate/triangulate.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/io/ply.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/rectify/sidecar.hpp"
#include "diastereo/triangulate/options.hpp"
#include "diastereo/triangulate/products.hpp"

namespace diastereo::triangulate {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Inputs {
  fs::path disparity_raster, disparity_sidecar, rectification;
};

Inputs locate_inputs(const TriangulateJob& job) {
  Inputs in;
  const bool given_sidecar = job.disparity.extension() == ".json";
  in.disparity_sidecar = given_sidecar ? job.disparity : io::sidecar_path_for(job.disparity);
  in.disparity_raster =
      given_sidecar ? fs::path(job.disparity).replace_extension(".tif") : job.disparity;
  if (!fs::exists(in.disparity_raster))
    throw_input_error(in.disparity_raster.string(), ": no such disparity raster");
  in.rectification = job.rectification;
  if (in.rectification.empty()) {
    if (!fs::exists(in.disparity_sidecar))
      throw_input_error(in.disparity_raster.string(), ": its sidecar ",
                        in.disparity_sidecar.string(),
                        " is missing; give the rectification with --rect rect.json");
    const nlohmann::json doc = io::read_sidecar(in.disparity_sidecar, "disparity");
    in.rectification = io::resolve_from_sidecar(
        in.disparity_sidecar,
        io::sidecar_field<std::string>(doc, "/inputs/rectification", in.disparity_sidecar));
  }
  return in;
}

ImageF read_disparity(const fs::path& path, const rectify::Rectification& r) {
  const io::RasterInfo info = io::raster_info(path);
  if (info.bands.size() != 1)
    throw_input_error(path.string(), ": a disparity has 1 band, not ", info.bands.size());
  if (info.width != r.width || info.height != r.height)
    throw_input_error(path.string(), ": the disparity is ", info.width, "x", info.height,
                      " but its rect.json says the rectified pair is ", r.width, "x", r.height);
  return io::read_raster(path);
}

void check_some_disparity(const ImageF& d, const fs::path& path) {
  if (std::none_of(d.values().begin(), d.values().end(), [](float v) { return std::isfinite(v); }))
    throw_input_error(path.string(),
                      ": no valid disparity (every pixel is NaN); nothing to "
                      "triangulate");
}

nlohmann::json quantiles(std::vector<float> values) {
  if (values.empty()) return nullptr;
  std::sort(values.begin(), values.end());
  auto at = [&](double q) { return double(values[std::size_t(q * (values.size() - 1))]); };
  double sum = 0;
  for (float v : values) sum += v;
  return {{"mean", sum / values.size()},
          {"median", at(0.5)},
          {"p90", at(0.9)},
          {"p99", at(0.99)},
          {"max", values.back()}};
}

std::vector<float> finite_values(const ImageF& image) {
  std::vector<float> out;
  for (float v : image.values())
    if (std::isfinite(v)) out.push_back(v);
  return out;
}

nlohmann::json counts_json(const TriangulationCounts& c, std::int64_t filtered) {
  return {{"pixels", c.pixels},
          {"with_disparity", c.with_disparity},
          {"trimmed", c.trimmed},
          {"outside_roi", c.outside_roi},
          {"not_converged", c.not_converged},
          {"epipolar_rejected", c.epipolar_rejected},
          {"outside_crs", c.outside_crs},
          {"isolated_removed", filtered},
          {"solved_exactly", c.exact_fallbacks},
          {"points", c.points - filtered}};
}

// The table's options as they ran (triangulate/options.hpp), with the CRS, the ROI, the GSD
// measured for the filter and what the tool's other flags chose.
nlohmann::json params_json(const TriangulateJob& job, int epsg, double gsd) {
  const TriangulationOptions& o = job.options;
  nlohmann::json params = triangulate_options().params(job);
  params["crs"] = "EPSG:" + std::to_string(epsg);
  if (!std::isfinite(o.max_epipolar_error_px)) params["max_epipolar_error_px"] = "inf";
  params["left_roi"] = o.left_roi ? nlohmann::json{o.left_roi->x, o.left_roi->y, o.left_roi->width,
                                                   o.left_roi->height}
                                  : nlohmann::json(nullptr);
  params["gsd_m"] = gsd;
  params["colours"] = job.colours;
  params["solver"] = o.exact ? "exact" : "lattice";
  return params;
}

void write_float(const fs::path& path, const ImageF& image, const TriangulateJob& job,
                 const std::string& description) {
  io::WriteOptions w;
  w.use(job.raster_format);
  w.band_descriptions = {description};
  io::write_raster(path, image, w);
}

// A cloud named with the other format's extension would be misread by every later tool.
void check_cloud_extension(const TriangulateJob& job, const fs::path& cloud) {
  if (!job.write_cloud) return;
  const std::string expected = io::extension_of(job.cloud_format);
  const std::string given = cloud.extension().string();
  if (given != expected && (given == ".ply" || given == ".las" || given == ".laz"))
    throw_usage_error("the cloud ", cloud.string(), " has the extension ", given,
                      " but --format is ", io::cloud_format_names().name(job.cloud_format),
                      " (expected ", expected, given == ".laz" ? "; LAZ is not supported" : "",
                      ")");
}

// Checked before any work, so that a cloud that cannot be written leaves no heights behind
// either. The heights' own folder is created; a cloud given elsewhere must name a folder that
// exists (a typo there should not create folders).
void check_cloud_folder(const TriangulateJob& job, const fs::path& cloud) {
  if (!job.write_cloud) return;
  const fs::path folder = cloud.has_parent_path() ? cloud.parent_path() : fs::path(".");
  const fs::path heights_folder = job.output.has_parent_path() ? job.output.parent_path() : ".";
  std::error_code ec;
  if (fs::absolute(folder).lexically_normal() != fs::absolute(heights_folder).lexically_normal() &&
      !fs::is_directory(folder, ec))
    throw_usage_error("the cloud ", cloud.string(), " cannot be written: its folder ",
                      folder.string(), " does not exist");
}

// The cloud in the job's format; returns the number of points written.
std::uint64_t write_cloud(const TriangulateJob& job, const fs::path& cloud,
                          const RectifiedPoints& points, const ImageF& colours) {
  if (job.cloud_format == io::CloudFormat::Las)
    return write_las_cloud(cloud, points, colours, job.pair_index);
  const io::PlyCloud ply = make_cloud(points, colours);
  io::write_ply(cloud, ply);
  return ply.size();
}

void check_no_collision(const TriangulateJob& job, const fs::path& cloud) {
  if (job.write_cloud && io::sidecar_path_for(cloud) == io::sidecar_path_for(job.output))
    throw_usage_error("the heights ", job.output.string(), " and the cloud ", cloud.string(),
                      " would share the sidecar ", io::sidecar_path_for(cloud).string(),
                      "; give them different names");
}

}  // namespace

fs::path epipolar_error_path_for(const fs::path& heights) {
  fs::path p = heights;
  return p.replace_extension(".epipolar.tif");
}

fs::path cloud_path_for(const fs::path& heights, io::CloudFormat format) {
  return heights.parent_path() / ("cloud" + io::extension_of(format));
}

int parse_epsg(const std::string& crs) {
  std::string_view s(crs);
  if (s.size() > 5 && (s.substr(0, 5) == "EPSG:" || s.substr(0, 5) == "epsg:")) s.remove_prefix(5);
  int code = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), code);
  if (ec != std::errc() || end != s.data() + s.size() || code <= 0)
    throw_usage_error("t_srs: expected EPSG:<code> (e.g. EPSG:32617), got '", crs, "'");
  return code;
}

nlohmann::json run_triangulate(const TriangulateJob& job, const io::Provenance& provenance,
                               const Execution& execution) {
  triangulate_options().validate(job);
  const Clock::time_point start = Clock::now();
  const fs::path cloud =
      job.cloud.empty() ? cloud_path_for(job.output, job.cloud_format) : job.cloud;
  check_cloud_extension(job, cloud);
  check_cloud_folder(job, cloud);
  check_no_collision(job, cloud);
  const Inputs in = locate_inputs(job);
  const rectify::RectifiedPair pair = rectify::read_rectification(in.rectification);
  const rectify::Rectification& r = pair.rectification;
  const ImageF disparity = read_disparity(in.disparity_raster, r);
  check_some_disparity(disparity, in.disparity_raster);

  TriangulationOptions options = job.options;
  options.epsg =
      job.t_srs.empty() ? default_epsg(pair.inputs.left_rpc, r.roi) : parse_epsg(job.t_srs);
  // The rays are cast where the RPCs see the points: the rectification's vertical correction s
  // (its H_right is T(t, s)·H₀) moved the right image onto the content, across the epipolar
  // lines, by the pair's pointing error. Taken back out of the right image, as s2p triangulates
  // through its pointing correction of the secondary image, the right pixel is back on its RPC
  // epipolar curve; left in, every point would be s pixels off its curve and refused
  // (docs/triangulate.md, "Pointing error").
  const PairGeometry geometry{pair.inputs.left_rpc, pair.inputs.right_rpc, r.h_left,
                              Homography::translation(0, -r.vertical_s) * r.h_right};
  const Clock::time_point t0 = Clock::now();
  RectifiedPoints points = triangulate_disparity(disparity, geometry, options, execution);
  const double triangulation_s = seconds_since(t0);
  IsolatedPointFilter filter = job.filter;
  if (filter.radius_m > 0 && filter.gsd_m <= 0) filter.gsd_m = grid_gsd(points);
  const std::int64_t filtered = remove_isolated_points(points, filter, execution);
  const std::int64_t kept = points.counts.points - filtered;
  if (kept == 0 && !job.allow_empty)
    throw_input_error(
        in.disparity_raster.string(), ": no point survived (", points.counts.not_converged,
        " did not converge, ", points.counts.epipolar_rejected, " were farther than ",
        options.max_epipolar_error_px, " px from their epipolar curve, ", filtered,
        " isolated); check that the disparity belongs to ", in.rectification.string());

  if (!job.output.parent_path().empty()) fs::create_directories(job.output.parent_path());
  const fs::path error_path =
      job.epipolar_error.empty() ? epipolar_error_path_for(job.output) : job.epipolar_error;
  write_float(job.output, points.height, job, "height above the WGS84 ellipsoid (m)");
  write_float(error_path, points.epipolar_error, job, "epipolar error (right-image px)");
  if (!job.left_grid.empty())
    write_float(job.left_grid, heights_on_left_grid(points.height, r.h_left, r.roi), job,
                "height above the WGS84 ellipsoid (m), left image grid");

  const fs::path sidecar = io::sidecar_path_for(job.output);
  const nlohmann::json inputs = {
      {"disparity", io::path_for_sidecar(sidecar, fs::absolute(in.disparity_raster))},
      {"rectification", io::path_for_sidecar(sidecar, fs::absolute(in.rectification))}};
  nlohmann::json common;
  common["crs"] = "EPSG:" + std::to_string(options.epsg);
  common["vertical"] = "metres above the WGS84 ellipsoid (EPSG:4979)";
  common["counts"] = counts_json(points.counts, filtered);
  common["epipolar_error_px"] = quantiles(finite_values(points.epipolar_error));
  common["height_m"] = quantiles(finite_values(points.height));

  if (job.write_cloud) {
    const Clock::time_point tc = Clock::now();
    const std::uint64_t count =
        write_cloud(job, cloud, points, job.colours ? io::read_raster(pair.left_image) : ImageF());
    nlohmann::json doc = io::make_sidecar(
        kPointCloudKind, provenance,
        {{"disparity", inputs["disparity"]},
         {"heights", io::path_for_sidecar(io::sidecar_path_for(cloud), fs::absolute(job.output))}},
        params_json(job, options.epsg, filter.gsd_m));
    doc.update(common);
    doc["cloud"] = io::path_for_sidecar(io::sidecar_path_for(cloud), fs::absolute(cloud));
    doc["format"] = io::cloud_format_names().name(job.cloud_format);
    doc["count"] = count;
    doc["timings_s"] = {{"write", seconds_since(tc)}};
    io::write_sidecar(io::sidecar_path_for(cloud), doc);
  }

  nlohmann::json doc = io::make_sidecar(kHeightsKind, provenance, inputs,
                                        params_json(job, options.epsg, filter.gsd_m));
  doc.update(common);
  doc["size"] = {disparity.width(), disparity.height()};
  doc["grid"] = "rectified left (rect.json H_left); NaN where no point was kept";
  doc["epipolar_error"] = io::path_for_sidecar(sidecar, fs::absolute(error_path));
  doc["cloud"] = job.write_cloud
                     ? nlohmann::json(io::path_for_sidecar(sidecar, fs::absolute(cloud)))
                     : nlohmann::json(nullptr);
  if (!job.left_grid.empty()) {
    const int x0 = int(std::floor(r.roi.x)), y0 = int(std::floor(r.roi.y));
    doc["left_grid"] = {{"file", io::path_for_sidecar(sidecar, fs::absolute(job.left_grid))},
                        {"origin", {x0, y0}},
                        {"meaning", "pixel (i, j) is left image pixel (origin + (i, j))"}};
  }
  const double total = seconds_since(start);
  doc["timings_s"] = {{"triangulation", triangulation_s},
                      {"lattice", points.lattice_seconds},
                      {"per_pixel", points.solve_seconds},
                      {"total", total}};
  // Whole call (PROJ set-up and the lattice included), and the per-pixel loop alone.
  doc["points_per_second"] =
      triangulation_s > 0 ? points.counts.with_disparity / triangulation_s : 0.0;
  doc["per_pixel_points_per_second"] =
      points.solve_seconds > 0 ? points.counts.with_disparity / points.solve_seconds : 0.0;
  io::write_sidecar(sidecar, doc);
  return doc;
}

}  // namespace diastereo::triangulate
