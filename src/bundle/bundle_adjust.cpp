// Images → tie point tracks → shifts → corrected RPC sidecars and bundle.json
// (docs/bundle-adjust.md).

#include "diastereo/bundle/bundle_adjust.hpp"

#include <algorithm>
#include <chrono>
#include <exception>
#include <map>

#include "diastereo/bundle/options.hpp"
#include "diastereo/bundle/refine.hpp"
#include "diastereo/core/error.hpp"
#include "diastereo/core/progress.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/match/descriptor_match.hpp"
#include "diastereo/match/filters.hpp"
#include "diastereo/match/matcher.hpp"
#include "diastereo/rpc/json.hpp"
#include "diastereo/rpc/read.hpp"
#include "diastereo/rpc/summary.hpp"

namespace diastereo::bundle {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Loaded {
  rpc::RpcModel rpc;
  std::array<int, 2> size{0, 0};
  Window window;
  mask::ImageMask mask;
  std::vector<Point2> points;
  match::Features features;
  Chip chip;  // the matching band of the window, for the refinement
};

void check_job(const BundleJob& job) {
  if (job.images.size() < 2)
    throw_usage_error("bundle adjustment needs two images or more, got ", job.images.size());
  if (job.output_dir.empty()) throw_usage_error("no output folder given (-o)");
  bundle_options().validate(job);
  if (job.altitude_range && !((*job.altitude_range)[0] < (*job.altitude_range)[1]))
    throw_usage_error("the altitude range must be [min, max] with min < max");
}

std::array<double, 2> heights(const BundleJob& job, const rpc::RpcModel& reference) {
  return job.altitude_range.value_or(
      std::array<double, 2>{reference.min_altitude(), reference.max_altitude()});
}

std::vector<Loaded> load_images(const BundleJob& job) {
  std::vector<Loaded> images(job.images.size());
  for (std::size_t k = 0; k < job.images.size(); ++k) {
    const BundleImage& e = job.images[k];
    match::MatchImage header = match::read_match_image(e.image, Window{0, 0, 1, 1});
    images[k].size = header.full_size;
    images[k].rpc = rpc::image_rpc(e.image, e.rpc);
  }
  const std::array<double, 2> h = heights(job, images[0].rpc);
  for (std::size_t k = 0; k < job.images.size(); ++k)
    if (!job.images[k].masks.empty()) {
      mask::Placement placement;
      placement.rpc = images[k].rpc;
      placement.height = 0.5 * (h[0] + h[1]);
      placement.dem = job.dem;
      images[k].mask = mask::ImageMask(job.images[k].masks, images[k].size, placement);
    }
  const std::array<int, 2> ref_size = images[0].size;
  images[0].window = job.roi.value_or(Window{0, 0, ref_size[0], ref_size[1]});
  for (std::size_t k = 1; k < images.size(); ++k)
    images[k].window = match::right_window_for(images[0].rpc, images[k].rpc, images[0].window, h[0],
                                               h[1], images[k].size, 32);
  return images;
}

void detect(const BundleJob& job, Loaded& image, const fs::path& path) {
  match::MatchImage chip =
      match::read_match_image(path, image.window, match::RpcNeed::None, image.mask);
  match::FeatureOptions options;
  options.method = match::FeatureMethod::Sift;
  options.max_keypoints = job.max_keypoints;
  image.features = match::detect_features(chip.pixels, options, chip.mask, chip.origin);
  image.chip = {match::matching_band(chip.pixels), {double(chip.origin.x), double(chip.origin.y)}};
  image.points.resize(image.features.size());
  for (std::size_t i = 0; i < image.features.size(); ++i) image.points[i] = image.features.point(i);
}

// Matches of images a and b as keypoint indices: ratio test, mutual check, and the band
// around the RPC epipolar lines (pointing errors of a few pixels stay well inside it).
std::vector<std::array<int, 2>> match_pair(const BundleJob& job, const Loaded& a, const Loaded& b,
                                           const std::array<double, 2>& h) {
  match::DescriptorMatchOptions options;
  options.ratio = job.ratio;
  options.flann = true;
  match::Matches matches = match::match_descriptors(a.features, b.features, options);
  const match::AffineFundamental f =
      match::rpc_affine_fundamental(a.rpc, b.rpc, match::pixel_area(a.window), h[0], h[1]);
  matches = match::keep_within_epipolar_band(matches, f, job.epipolar_band_px);
  auto index_of = [](const std::vector<Point2>& points) {
    std::map<std::pair<double, double>, int> index;
    for (std::size_t i = 0; i < points.size(); ++i)
      index.emplace(std::pair{points[i].x, points[i].y}, static_cast<int>(i));
    return index;
  };
  const auto ia = index_of(a.points), ib = index_of(b.points);
  std::vector<std::array<int, 2>> out;
  for (const match::Match& m : matches) {
    const auto u = ia.find({m.left.x, m.left.y}), v = ib.find({m.right.x, m.right.y});
    if (u != ia.end() && v != ib.end()) out.push_back({u->second, v->second});
  }
  return out;
}

// The map from offsets around `image a`'s window centre to offsets in image b, at height h:
// finite differences of localize-then-project over ±10 px.
LocalAffine local_affine(const Loaded& a, const Loaded& b, double h) {
  const Point2 c{a.window.x + 0.5 * a.window.width, a.window.y + 0.5 * a.window.height};
  auto transfer = [&](double dx, double dy) {
    const rpc::Localization g = rpc::localize(a.rpc, {c.x + dx, c.y + dy}, h);
    return rpc::project(b.rpc, {g.lon, g.lat, h});
  };
  const Point2 o = transfer(0, 0), px = transfer(10, 0), py = transfer(0, 10);
  LocalAffine m{(px.x - o.x) / 10, (py.x - o.x) / 10, (px.y - o.y) / 10, (py.y - o.y) / 10};
  if (!std::isfinite(m.a + m.b + m.c + m.d)) m = LocalAffine{};
  return m;
}

// Every observation of a track refined against its first one (the same template for all, so
// that the track stays one ground point); observations that do not correlate are dropped.
std::vector<Track> refine_tracks(const std::vector<Track>& tracks,
                                 const std::vector<Loaded>& images, double h, int threads) {
  const std::size_t n = images.size();
  std::vector<LocalAffine> affine(n * n);
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = 0; b < n; ++b)
      if (a != b) affine[a * n + b] = local_affine(images[a], images[b], h);
  // Each track on its own (the chips are only read): in parallel, kept in their order.
  std::vector<Track> refined(tracks.size());
  const std::ptrdiff_t count = static_cast<std::ptrdiff_t>(tracks.size());
#pragma omp parallel for num_threads(threads) schedule(dynamic, 64)
  for (std::ptrdiff_t i = 0; i < count; ++i) {
    const Track& t = tracks[i];
    Track& r = refined[i];
    r = {t.front()};
    const Loaded& anchor = images[t.front().image];
    for (std::size_t k = 1; k < t.size(); ++k) {
      const Observation& o = t[k];
      const auto p = refine_tie_point(anchor.chip, t.front().pixel, images[o.image].chip, o.pixel,
                                      affine[t.front().image * n + o.image]);
      if (p) r.push_back({o.image, *p});
    }
  }
  std::vector<Track> out;
  for (Track& t : refined)
    if (t.size() >= 2) out.push_back(std::move(t));
  return out;
}

// The images by path: the order the solve sees them in, whatever order they were listed in.
std::vector<std::size_t> canonical_order(const BundleJob& job) {
  std::vector<std::size_t> order(job.images.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  auto key = [&](std::size_t k) {
    return std::pair{fs::absolute(job.images[k].image).lexically_normal().string(),
                     job.images[k].rpc.string()};
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
  return order;
}

json window_json(const Window& w) {
  return {w.x, w.y, w.width, w.height};
}

}  // namespace

json job_inputs_json(const BundleJob& job) {
  json images = json::array();
  for (const BundleImage& e : job.images)
    images.push_back({{"image", fs::absolute(e.image).string()},
                      {"rpc", e.rpc.empty() ? json(nullptr) : json(fs::absolute(e.rpc).string())}});
  return {{"images", images}};
}

// The table's options (bundle/options.hpp), with the region, the DEM and the heights tied.
json job_params_json(const BundleJob& job) {
  json params = bundle_options().params(job);
  params["roi"] = job.roi ? window_json(*job.roi) : json(nullptr);
  params["dem"] = job.dem.empty() ? json(nullptr) : json(fs::absolute(job.dem.file).string());
  params["dem_vertical"] = job.dem.vertical;
  params["altitude_range"] = job.altitude_range ? json(*job.altitude_range) : json(nullptr);
  return params;
}

std::optional<BundleResult> reusable_result(const BundleJob& job) {
  const fs::path path = job.output_dir / "bundle.json";
  if (!fs::exists(path)) return std::nullopt;
  try {
    BundleResult result;
    result.report = io::read_sidecar(path, kBundleKind);
    json params = result.report.at("params");
    params.erase("altitude_range_used");
    if (result.report.at("inputs") != job_inputs_json(job) || params != job_params_json(job))
      return std::nullopt;
    for (std::size_t k = 0; k < job.images.size(); ++k) {
      result.rpc_files.push_back(corrected_rpc_path(job.output_dir, int(k), job.images[k].image));
      rpc::read_rpc_json(result.rpc_files.back());  // complete and readable
    }
    return result;
  } catch (const std::exception&) {
    return std::nullopt;  // damaged or of another version: solve again
  }
}

fs::path corrected_rpc_path(const fs::path& output_dir, int index, const fs::path& image) {
  char prefix[16];
  std::snprintf(prefix, sizeof prefix, "%02d_", index);
  return output_dir / (prefix + image.stem().string() + ".rpc.json");
}

BundleResult run_bundle_adjust(const BundleJob& job, const io::Provenance& provenance,
                               const Execution& execution) {
  const auto start = std::chrono::steady_clock::now();
  json timings = json::object();
  auto lap = [&, last = start](const char* stage) mutable {
    const auto now = std::chrono::steady_clock::now();
    timings[stage] = std::chrono::duration<double>(now - last).count();
    last = now;
  };
  check_job(job);
  std::vector<Loaded> images = load_images(job);
  const std::size_t n = images.size();
  const std::size_t pair_count = n * (n - 1) / 2;
  ProgressCounter progress(execution.progress_sink(), n + pair_count + 1, "bundle adjustment");
  // One image per thread (GDAL reads and OpenCV's SIFT are independent per image); an error is
  // rethrown after the loop, the first image's first.
  const int threads = execution.resolved_threads();
  std::vector<std::exception_ptr> failed(n);
  const std::ptrdiff_t count = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for num_threads(std::min <int>(threads, int(n))) schedule(dynamic, 1)
  for (std::ptrdiff_t k = 0; k < count; ++k) {
    try {
      detect(job, images[k], job.images[k].image);
    } catch (...) {
      failed[k] = std::current_exception();
    }
  }
  for (const std::exception_ptr& e : failed)
    if (e) std::rethrow_exception(e);
  progress.advance(n);
  lap("detection");
  const std::array<double, 2> h = heights(job, images[0].rpc);
  // Tie points are matched, linked, refined and solved with the images in the order of their
  // paths, not as listed: listing the same images in another order then changes nothing but
  // the reference image's window (docs/design/bundle-adjustment.md §2, "The gauge").
  const std::vector<std::size_t> order = canonical_order(job);
  std::vector<Loaded> sorted;
  for (std::size_t k : order) sorted.push_back(images[k]);
  std::vector<std::array<int, 2>> pairs;
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) pairs.push_back({int(a), int(b)});
  // Every pair on its own (FLANN's index is rebuilt per call from a fixed seed, per thread).
  std::vector<std::vector<std::array<int, 2>>> matches(pairs.size());
  std::vector<std::exception_ptr> match_failed(pairs.size());
  const std::ptrdiff_t pair_total = static_cast<std::ptrdiff_t>(pairs.size());
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
  for (std::ptrdiff_t k = 0; k < pair_total; ++k) {
    try {
      matches[k] = match_pair(job, sorted[pairs[k][0]], sorted[pairs[k][1]], h);
    } catch (...) {
      match_failed[k] = std::current_exception();
    }
  }
  for (const std::exception_ptr& e : match_failed)
    if (e) std::rethrow_exception(e);
  json pair_report = json::array();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const std::size_t a = order[pairs[k][0]], b = order[pairs[k][1]];
    pair_report.push_back(
        {{"images", {std::min(a, b), std::max(a, b)}}, {"tie_points", matches[k].size()}});
  }
  progress.advance(pairs.size());
  std::vector<std::vector<Point2>> points;
  for (const Loaded& image : sorted) points.push_back(image.points);
  std::vector<Track> tracks = link_tracks(points, pairs, matches);
  lap("matching");
  if (job.refine) tracks = refine_tracks(tracks, sorted, 0.5 * (h[0] + h[1]), threads);
  lap("refinement");
  std::vector<rpc::RpcModel> rpcs;
  for (const Loaded& image : sorted) rpcs.push_back(image.rpc);
  std::optional<io::ReferenceDem> dem;
  GroundHeight ground;
  if (!job.dem.empty()) {
    const Window& w = images[0].window;
    dem.emplace(rpc::dem_under(job.dem, images[0].rpc,
                               Box{double(w.x), double(w.y), double(w.width), double(w.height)}));
    ground = [&dem](double lon, double lat) { return dem->height(lon, lat); };
  }
  const Solution sorted_solution =
      solve_shifts(rpcs, tracks, 0.5 * (h[0] + h[1]), job.solve, ground);
  lap("solve");
  Solution solution = sorted_solution;
  for (std::size_t k = 0; k < n; ++k) solution.shifts[order[k]] = sorted_solution.shifts[k];

  fs::create_directories(job.output_dir);
  BundleResult result;
  json per_image = json::array();
  const std::string reference = job.images[0].image.filename().string();
  for (std::size_t k = 0; k < n; ++k) {
    const ImageShift& s = solution.shifts[k];
    const rpc::RpcModel model = corrected(images[k].rpc, s.dx_px, s.dy_px, reference);
    const fs::path file = corrected_rpc_path(job.output_dir, int(k), job.images[k].image);
    io::write_file_atomically(file, rpc::to_json(model).dump(2) + "\n");
    result.rpc_files.push_back(file);
    per_image.push_back({{"image", io::path_for_sidecar(job.output_dir / "bundle.json",
                                                        fs::absolute(job.images[k].image))},
                         {"rpc", file.filename().string()},
                         {"window", window_json(images[k].window)},
                         {"keypoints", images[k].points.size()},
                         {"dx_px", s.dx_px},
                         {"dy_px", s.dy_px},
                         {"observations", s.observations},
                         {"rms_before_px", s.rms_before_px},
                         {"rms_after_px", s.rms_after_px}});
  }
  json params = job_params_json(job);
  params["altitude_range_used"] = {h[0], h[1]};
  result.report = io::make_sidecar(kBundleKind, provenance, job_inputs_json(job), params);
  result.report["reference"] = reference;
  result.report["images"] = per_image;
  result.report["pairs"] = pair_report;
  result.report["tracks"] = {{"linked", solution.tracks},
                             {"inliers", solution.inlier_tracks},
                             {"three_images_or_more", solution.multi_image_tracks}};
  result.report["dem"] = nullptr;
  if (solution.dem)
    result.report["dem"] = {{"file", fs::absolute(job.dem.file).string()},
                            {"vertical", dem->vertical()},
                            {"tracks", solution.dem->tracks},
                            {"offset_before_m", solution.dem->before_m},
                            {"offset_after_m", solution.dem->after_m},
                            {"mad_m", solution.dem->mad_m}};
  result.report["gauge"] = solution.dem ? "dem" : "least correction";
  result.report["rms_before_px"] = solution.rms_before_px;
  result.report["rms_after_px"] = solution.rms_after_px;
  timings["total"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.report["timings_s"] = timings;
  progress.advance(1);
  io::write_sidecar(job.output_dir / "bundle.json", result.report);
  return result;
}

}  // namespace diastereo::bundle
