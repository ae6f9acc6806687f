#include "diastereo/stereo/monster_infer.hpp"

#include <chrono>
#include <cmath>

#include "diastereo/core/error.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/net/error.hpp"
#include "diastereo/net/runners.hpp"
#include "diastereo/stereo/options.hpp"
#include "diastereo/stereo/sgm_match.hpp"

namespace diastereo::stereo {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

ErrorKind error_kind(diastereo::net::NetErrorKind kind) {
  switch (kind) {
    case diastereo::net::NetErrorKind::Usage: return ErrorKind::Usage;
    case diastereo::net::NetErrorKind::Input: return ErrorKind::Input;
    case diastereo::net::NetErrorKind::Resource: return ErrorKind::Resource;
    default: return ErrorKind::Runtime;
  }
}

// How rect.json's disparity range is brought into the network's reach [0, max_disp]
// (docs/monster-infer.md, "The network's reach"). MonSter cannot output negative disparities and
// its cost volume ends at max_disp, so a range outside is never fed to it: a range no wider than
// the reach is moved into it by a whole-pixel shift of the right image (the rectification's
// translation t, changed after the fact, and undone on the output); a wider one is refused.
struct RangeFit {
  int shift = 0;  // px the right image moves right; the network sees d − shift
  int reach = 0;  // the largest disparity asked of the network, rounded up
  std::vector<std::string> notes;
};

// The disparities to bring into reach: the range asked for, else rect.json's (as it is, not
// rounded: the shift is computed on it).
struct Range {
  double d_min = 0, d_max = 0;
  std::string source;  // for messages
};

Range disparity_range(const MonsterInferJob& job, const ResolvedPair& pair) {
  if (job.range) {
    search_range(pair, job.range);  // checks it
    return {double((*job.range)[0]), double((*job.range)[1]), "the range asked for"};
  }
  search_range(pair, std::nullopt);  // refuses two images without a range
  return {(*pair.range)[0], (*pair.range)[1], "rect.json's range"};
}

RangeFit fit_range(const Range& r, int max_disp, int width, const std::string& where,
                   const MonsterInferJob& job) {
  const double span = r.d_max - r.d_min;
  if (!std::isfinite(span) || span < 0)
    throw_input_error(where, ": disparity_range [", r.d_min, ", ", r.d_max, "] is not a range");
  if (span > max_disp)
    throw_input_error(
        where, ": the disparity range [", r.d_min, ", ", r.d_max, "] spans ", span,
        " px, more than the network's reach [0, ", max_disp,
        "] (diastereo.json max_disp): MonSter would answer the farthest pixels wrongly. "
        "Narrow the altitude range (rpc-rectify --alt-range, or the pipeline's "
        "rectification.altitude_range), use smaller tiles (tiles.size), or export with a larger "
        "--max-disp");
  RangeFit fit;
  if (r.d_min < 0 || r.d_max > max_disp) {
    if (job.strict_range)
      throw_input_error(where, ": the disparity range [", r.d_min, ", ", r.d_max,
                        "] is not inside the network's reach [0, ", max_disp,
                        "] (refused: --strict-range; without it the right image is shifted)");
    // Centred in the reach: the most room on both sides for heights the range missed.
    fit.shift = static_cast<int>(std::lround((r.d_min + r.d_max - max_disp) / 2));
    fit.notes.push_back(
        cat(r.source, " [", r.d_min, ", ", r.d_max, "] is outside the network's reach [0, ",
            max_disp, "]: the right image is shifted by ", fit.shift,
            " px so that the network sees [", r.d_min - fit.shift, ", ", r.d_max - fit.shift, "]"));
  }
  fit.reach = static_cast<int>(std::ceil(std::max(0.0, r.d_max - fit.shift)));
  // On the unshifted range: a match x − d left of the image stays unmatched whatever the shift.
  if (r.d_min >= width)
    throw_input_error(where, ": every disparity of [", r.d_min, ", ", r.d_max,
                      "] is wider than the ", width,
                      "-px image the network sees: no pixel can find its match; rectify a "
                      "larger region or widen the canvas (rpc-rectify --extend-left)");
  return fit;
}

stereo_net::PlanarImage to_planar(const ImageF& image) {
  return {image.width(), image.height(), image.bands(), image.values()};
}

// NaN where the left pixel has no data, or its match (u − d, v) falls outside the right image
// or on a right pixel without data: the network answers everywhere, the stage must not.
std::size_t mask_unmatched(ImageF& d, const ImageF& left, const ImageF& right) {
  std::size_t valid = 0;
  const auto no_data = [](const ImageF& image, int x, int y) {
    for (int b = 0; b < image.bands(); ++b)
      if (!std::isfinite(image(x, y, b))) return true;
    return false;
  };
  for (int y = 0; y < d.height(); ++y)
    for (int x = 0; x < d.width(); ++x) {
      float& v = d(x, y);
      if (!std::isfinite(v)) continue;
      const double u = x - static_cast<double>(v);
      const int ur = static_cast<int>(std::lround(u));
      if (no_data(left, x, y) || u < -0.5 || ur >= right.width() || ur < 0 || no_data(right, ur, y))
        v = NAN;
      else
        ++valid;
    }
  return valid;
}

stereo_net::ModelRequest model_request(const MonsterInferJob& job) {
  stereo_net::ModelRequest r;
  r.device = job.device;
  r.precision = stereo_net::parse_precision(job.precision);
  r.architecture = job.architecture;
  r.iterations = job.iterations;
  r.batch = job.batch;
  return r;
}

stereo_net::RunOptions run_options(const MonsterInferJob& job, const Execution& execution,
                                   const RangeFit& fit) {
  stereo_net::RunOptions o;
  o.right_shift = fit.shift;
  o.tiles.reach = fit.reach;
  o.normalization = stereo_net::parse_normalization(job.normalize);
  if (job.tile) o.tiles.tile = stereo_net::InputShape{(*job.tile)[0], (*job.tile)[1], ""};
  o.tiles.overlap = job.overlap;
  o.centre_crop = job.centre_crop;
  Progress* progress = &execution.progress_sink();
  o.progress = [progress](double f) { progress->update(f, "tiles"); };
  return o;
}

nlohmann::json shapes_json(const stereo_net::StereoMetadata& m) {
  nlohmann::json shapes = nlohmann::json::array();
  for (const stereo_net::InputShape& s : m.shapes)
    shapes.push_back({{"width", s.width}, {"height", s.height}, {"method", s.method}});
  return shapes;
}

nlohmann::json tiles_json(const stereo_net::StereoResult& result) {
  nlohmann::json tiles = nlohmann::json::array();
  for (const stereo_net::TileTiming& t : result.tiles)
    tiles.push_back(
        {{"window", {t.tile.window.x, t.tile.window.y, t.tile.window.width, t.tile.window.height}},
         {"input", {t.tile.shape.width, t.tile.shape.height}},
         {"method", t.tile.shape.method},
         {"padding", {t.tile.pad_left, t.tile.pad_top}},
         {"seconds", t.seconds}});
  return tiles;
}

nlohmann::json stats_json(const stereo_net::NormalizationStats& s) {
  return {{"rule", s.rule}, {"low", s.low}, {"high", s.high}};
}

nlohmann::json params_json(const MonsterInferJob& job, const diastereo::net::StereoRunner& model) {
  nlohmann::json p = {{"device_requested", job.device},
                      {"device", model.device()},
                      {"precision", stereo_net::to_string(model.precision())},
                      {"normalize", job.normalize},
                      {"overlap", job.overlap},
                      {"centre_crop", job.centre_crop},
                      {"batch", model.metadata().batch},
                      {"strict_range", job.strict_range}};
  p["tile"] = job.tile ? nlohmann::json(*job.tile) : nlohmann::json(nullptr);
  return p;
}

nlohmann::json model_json(const MonsterInferJob& job, const fs::path& sidecar,
                          const diastereo::net::StereoRunner& model, const std::string& sha256) {
  const stereo_net::StereoMetadata& m = model.metadata();
  return {{"file", io::path_for_sidecar(sidecar, fs::absolute(job.model))},
          {"sha256", sha256},
          {"architecture", m.architecture},
          {"iterations", m.iterations},
          {"max_disp", m.max_disp},
          {"channels", m.channels},
          {"value_range", m.value_range},
          {"dtype", m.dtype},
          {"traced_device", m.device},
          {"batch", m.batch},
          {"input_shapes", shapes_json(m)},
          {"size_multiple", m.size_multiple}};
}

}  // namespace

bool monster_available() {
  return diastereo::net::torch_runners_built();
}

nlohmann::json run_monster_infer(const MonsterInferJob& job, const io::Provenance& provenance,
                                 const Execution& execution) {
  const auto start = Clock::now();
  if (job.model.empty()) throw_usage_error("monster-infer needs a model file (model)");
  monster_options().validate(job);
  const ResolvedPair pair = resolve_pair(job.input);
  std::vector<fs::path> inputs_read = pair_files(job.input, pair);
  inputs_read.push_back(job.model);
  io::refuse_output_over_inputs({job.output}, inputs_read);
  const Range range = disparity_range(job, pair);
  if (pair.left_bands != pair.right_bands)
    throw_input_error(pair.right_image.string(), ": has ", pair.right_bands,
                      " bands, the left image ", pair.left_bands);
  try {
    const std::unique_ptr<diastereo::net::StereoRunner> runner =
        diastereo::net::torch_runners().stereo(job.model.string(), model_request(job));
    const diastereo::net::StereoRunner& model = *runner;
    const int seen_width = job.centre_crop > 0 ? std::min(pair.width, job.centre_crop) : pair.width;
    const std::string where =
        (job.input.rectification.empty() ? pair.left_image : job.input.rectification).string();
    const RangeFit fit = fit_range(range, model.metadata().max_disp, seen_width, where, job);
    auto step = Clock::now();
    const std::string sha256 = io::sha256_file(job.model);
    const double hash_seconds = seconds_since(step);
    step = Clock::now();
    const ImageF left = read_pair_image(job.input, pair.left_image, job.input.left_masks);
    const ImageF right = read_pair_image(job.input, pair.right_image, job.input.right_masks);
    const double read_seconds = seconds_since(step);
    const stereo_net::StereoResult result =
        model.run(to_planar(left), to_planar(right), run_options(job, execution, fit));
    ImageF disparity(pair.width, pair.height);
    disparity.values() = result.disparity;
    const std::size_t valid = mask_unmatched(disparity, left, right);

    const fs::path sidecar_path = io::sidecar_path_for(job.output);
    if (!job.output.parent_path().empty()) fs::create_directories(job.output.parent_path());
    io::WriteOptions options;
    options.use(job.raster_format);
    options.band_descriptions = {"disparity (right pixel = (u - d, v))"};
    io::write_raster(job.output, disparity, options);

    nlohmann::json inputs = pair_inputs_json(job.input, pair, sidecar_path);
    inputs["model"] = io::path_for_sidecar(sidecar_path, fs::absolute(job.model));
    nlohmann::json doc =
        io::make_sidecar(kDisparityKind, provenance, inputs, params_json(job, model));
    doc["params"]["left_masks"] = mask::to_json(job.input.left_masks);
    doc["params"]["right_masks"] = mask::to_json(job.input.right_masks);
    doc["method"] = "monster";
    doc["device"] = model.device();
    doc["precision"] = stereo_net::to_string(model.precision());
    doc["convention"] = "left (u, v) matches right (u - d, v); NaN = no disparity";
    doc["size"] = {pair.width, pair.height};
    doc["disparity_range"] = {static_cast<int>(std::floor(range.d_min)),
                              static_cast<int>(std::ceil(range.d_max))};
    doc["network_range"] = {0, model.metadata().max_disp};
    doc["range_shift_px"] = fit.shift;
    doc["tile_reach_px"] = fit.reach;
    doc["model"] = model_json(job, sidecar_path, model, sha256);
    doc["crop"] = {{"offset", {result.crop.x, result.crop.y}},
                   {"size", {result.crop.width, result.crop.height}},
                   {"meaning", "the network saw only this part; the disparity is NaN outside"}};
    doc["normalization"] = {{"left", stats_json(result.left_stats)},
                            {"right", stats_json(result.right_stats)}};
    doc["tiles"] = tiles_json(result);
    doc["forward_calls"] = result.calls;
    const auto pixels = static_cast<double>(disparity.band_size());
    doc["valid_fraction"] = pixels > 0 ? valid / pixels : 0.0;
    doc["warnings"] = fit.notes;
    doc["timings_s"] = {{"load", model.load_seconds()},
                        {"sha256", hash_seconds},
                        {"read", read_seconds},
                        {"prepare", result.prepare_seconds},
                        {"forward", result.forward_seconds},
                        {"blend", result.blend_seconds},
                        {"total", seconds_since(start)}};
    io::write_sidecar(sidecar_path, doc);
    return doc;
  } catch (const diastereo::net::NetError& e) {
    throw Error(error_kind(e.kind()), e.what());
  }
}

}  // namespace diastereo::stereo
