#include "diastereo/rectify/sidecar.hpp"

#include "diastereo/core/error.hpp"
#include "diastereo/rpc/json.hpp"

namespace diastereo::rectify {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

json residuals_json(const ResidualStats& s) {
  return {{"count", s.count}, {"median", s.median}, {"mad", s.mad},
          {"min", s.min},     {"max", s.max},       {"p99_abs", s.p99_abs}};
}

ResidualStats residuals_from(const json& doc, const std::string& at, const fs::path& file) {
  ResidualStats s;
  s.count = io::sidecar_field<int>(doc, at + "/count", file);
  s.median = io::sidecar_field<double>(doc, at + "/median", file);
  s.mad = io::sidecar_field<double>(doc, at + "/mad", file);
  s.min = io::sidecar_field<double>(doc, at + "/min", file);
  s.max = io::sidecar_field<double>(doc, at + "/max", file);
  s.p99_abs = io::sidecar_field<double>(doc, at + "/p99_abs", file);
  return s;
}

Homography homography_from(const json& doc, const std::string& at, const fs::path& file) {
  const auto v = io::sidecar_field<std::vector<double>>(doc, at, file);
  if (v.size() != 9)
    throw_input_error(file.string(), ": field ", at, " must hold 9 numbers (row-major 3×3), has ",
                      v.size());
  std::array<double, 9> a{};
  std::copy(v.begin(), v.end(), a.begin());
  return Homography::from_row_major(a);
}

}  // namespace

void write_rectification(const fs::path& sidecar_path, const RectifiedPair& p, const json& params,
                         const io::Provenance& provenance) {
  const Rectification& r = p.rectification;
  const json inputs = {{"left",
                        {{"image", io::path_for_sidecar(sidecar_path, p.left_source)},
                         {"size", p.inputs.left_size},
                         {"rpc", rpc::to_json(p.inputs.left_rpc)}}},
                       {"right",
                        {{"image", io::path_for_sidecar(sidecar_path, p.right_source)},
                         {"size", p.inputs.right_size},
                         {"rpc", rpc::to_json(p.inputs.right_rpc)}}}};
  json doc = io::make_sidecar(kRectificationKind, provenance, inputs, params);
  doc["outputs"] = {{"left", io::path_for_sidecar(sidecar_path, p.left_image)},
                    {"right", io::path_for_sidecar(sidecar_path, p.right_image)}};
  doc["roi"] = {r.roi.x, r.roi.y, r.roi.width, r.roi.height};
  doc["H_left"] = r.h_left.row_major();
  doc["H_right"] = r.h_right.row_major();
  doc["size"] = {r.width, r.height};
  doc["flipped"] = r.flipped;
  doc["swapped"] = false;  // the left image stays the reference; polarity is fixed by the flip
  doc["disparity_range"] = {r.d_min, r.d_max};
  doc["altitude_range"] = {r.h_min, r.h_max};
  doc["translation"] = {{"t", r.translation_t}, {"s", r.vertical_s}};
  doc["fallback"] = r.fallback.empty() ? json() : json(r.fallback);
  doc["range"] = {
      {"source", r.range_source}, {"matches", r.range_matches}, {"context_px", r.range_context_px}};
  doc["matches"] = {{"method", p.matcher},
                    {"found", r.matches_found},
                    {"used", r.matches_used},
                    {"matcher_stats", p.match_stats}};
  doc["vertical_residuals"] = {{"before", residuals_json(r.before)},
                               {"after", residuals_json(r.after)}};
  doc["rpc_epipolar_rms_px"] = r.rpc_epipolar_rms_px;
  doc["affine_fundamental"] = {r.fundamental.a, r.fundamental.b, r.fundamental.c, r.fundamental.d,
                               r.fundamental.e};
  doc["warp"] = warp_mode_names().name(p.warp);
  io::write_sidecar(sidecar_path, doc);
}

RectifiedPair read_rectification(const fs::path& path) {
  const json doc = io::read_sidecar(path, kRectificationKind);
  RectifiedPair p;
  const auto resolve = [&](const char* at) {
    return io::resolve_from_sidecar(path, io::sidecar_field<std::string>(doc, at, path));
  };
  p.left_source = resolve("/inputs/left/image");
  p.right_source = resolve("/inputs/right/image");
  p.left_image = resolve("/outputs/left");
  p.right_image = resolve("/outputs/right");
  // Through sidecar_field: a missing field is an input error naming it, not a JSON exception.
  p.inputs.left_rpc = rpc::rpc_from_json(io::sidecar_field<json>(doc, "/inputs/left/rpc", path),
                                         path.string() + ": inputs.left.rpc");
  p.inputs.right_rpc = rpc::rpc_from_json(io::sidecar_field<json>(doc, "/inputs/right/rpc", path),
                                          path.string() + ": inputs.right.rpc");
  p.inputs.left_size = io::sidecar_field<std::array<int, 2>>(doc, "/inputs/left/size", path);
  p.inputs.right_size = io::sidecar_field<std::array<int, 2>>(doc, "/inputs/right/size", path);
  Rectification& r = p.rectification;
  r.h_left = homography_from(doc, "/H_left", path);
  r.h_right = homography_from(doc, "/H_right", path);
  const auto size = io::sidecar_field<std::array<int, 2>>(doc, "/size", path);
  r.width = size[0], r.height = size[1];
  if (r.width <= 0 || r.height <= 0)
    throw_input_error(path.string(), ": field size must be positive, got ", r.width, "x", r.height);
  r.flipped = io::sidecar_field<bool>(doc, "/flipped", path);
  const auto range = io::sidecar_field<std::array<double, 2>>(doc, "/disparity_range", path);
  r.d_min = range[0], r.d_max = range[1];
  if (!(r.d_max >= r.d_min))
    throw_input_error(path.string(), ": field disparity_range is inverted");
  const auto alt = io::sidecar_field<std::array<double, 2>>(doc, "/altitude_range", path);
  r.h_min = alt[0], r.h_max = alt[1];
  const auto roi = io::sidecar_field<std::array<double, 4>>(doc, "/roi", path);
  r.roi = {roi[0], roi[1], roi[2], roi[3]};
  r.translation_t = io::sidecar_field<double>(doc, "/translation/t", path);
  r.vertical_s = io::sidecar_field<double>(doc, "/translation/s", path);
  r.fallback = io::sidecar_field_or<std::string>(doc, "/fallback", path, "");
  r.range_source = io::sidecar_field_or<std::string>(doc, "/range/source", path, "");
  r.range_matches = io::sidecar_field_or<int>(doc, "/range/matches", path, 0);
  r.range_context_px = io::sidecar_field_or<double>(doc, "/range/context_px", path, 0.0);
  r.matches_found = io::sidecar_field<int>(doc, "/matches/found", path);
  r.matches_used = io::sidecar_field<int>(doc, "/matches/used", path);
  p.matcher = io::sidecar_field<std::string>(doc, "/matches/method", path);
  r.before = residuals_from(doc, "/vertical_residuals/before", path);
  r.after = residuals_from(doc, "/vertical_residuals/after", path);
  r.rpc_epipolar_rms_px = io::sidecar_field<double>(doc, "/rpc_epipolar_rms_px", path);
  const auto f = io::sidecar_field<std::array<double, 5>>(doc, "/affine_fundamental", path);
  r.fundamental = {f[0], f[1], f[2], f[3], f[4]};
  p.warp = warp_mode_names().parse(io::sidecar_field<std::string>(doc, "/warp", path));
  return p;
}

}  // namespace diastereo::rectify
