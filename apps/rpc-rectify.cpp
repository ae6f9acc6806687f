// rpc-rectify: epipolar rectification of an RPC image pair, safe for multi-date pairs.

#include <filesystem>
#include <iostream>
#include <optional>

#include "diastereo/cli/tool.hpp"
#include "diastereo/core/error.hpp"
#include "diastereo/io/raster.hpp"
#include "diastereo/match/learned.hpp"
#include "diastereo/match/matcher.hpp"
#include "diastereo/rectify/dem_range.hpp"
#include "diastereo/rectify/rectify.hpp"
#include "diastereo/rectify/sidecar.hpp"
#include "diastereo/rectify/warp.hpp"
#include "diastereo/rpc/read.hpp"

namespace {

using namespace diastereo;
namespace fs = std::filesystem;

struct Options {
  std::string left, right, out_dir;
  std::string left_rpc, right_rpc;
  std::vector<double> roi, alt_range;
  std::string dem;
  std::string matcher = "sift";
  std::string model;
  std::string warp = "float";
  std::vector<std::string> creation_options;
  rectify::RectifyOptions rect;
};

rpc::RpcModel load_rpc(const std::string& image, const std::string& rpc_file) {
  return rpc_file.empty() ? rpc::read_rpc_from_raster(image) : rpc::read_rpc(rpc_file);
}

std::array<int, 2> image_size(const std::string& path) {
  const io::RasterInfo info = io::raster_info(path);
  return {info.width, info.height};
}

// Matches on the preliminary rectified pair: the epipolar lines are rows there, so the
// F-RANSAC of the matcher is a weak check; the vertical gate of the rectification is the strong
// one.
rectify::RectifiedMatcher make_matcher(const Options& opt, match::MatchStats& stats) {
  match::PairMatchOptions m;
  if (opt.matcher == "disk-lightglue") {
    match::LearnedOptions learned;
    learned.model = opt.model;
    return [learned, m, &stats](const ImageF& left, const ImageF& right) {
      const match::MatchImage l = match::in_memory_image(left, "rectified left");
      const match::MatchImage r = match::in_memory_image(right, "rectified right");
      match::MatchResult result = match::learned_candidates(l, r, learned);
      result.matches =
          match::apply_geometric_filters(std::move(result.matches), l, r, m, result.stats);
      stats = result.stats;
      return result.matches;
    };
  }
  m.features.method = match::feature_method_from_string(opt.matcher);
  return [m, &stats](const ImageF& left, const ImageF& right) {
    match::MatchResult result = match::match_images(left, right, m);
    stats = result.stats;
    return result.matches;
  };
}

void write_rectified(const fs::path& path, const ImageF& image, rectify::WarpMode mode,
                     const std::vector<std::string>& creation_options) {
  io::WriteOptions w;
  w.creation_options = creation_options;
  if (mode == rectify::WarpMode::Float) {
    io::write_raster(path, image, w);
    return;
  }
  ImageU8 bytes(image.width(), image.height(), image.bands());
  for (std::size_t i = 0; i < image.size(); ++i)
    bytes.data()[i] = static_cast<std::uint8_t>(image.data()[i]);
  io::write_raster(path, bytes, w);
}

int run(const Options& opt, const cli::Context& ctx) {
  const fs::path out(opt.out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw_usage_error("cannot create output folder ", out.string(), ": ", ec.message());

  rectify::PairInputs pair{load_rpc(opt.left, opt.left_rpc), load_rpc(opt.right, opt.right_rpc),
                           image_size(opt.left), image_size(opt.right)};
  rectify::RectifyOptions options = opt.rect;
  if (opt.roi.size() == 4) options.roi = match::Box{opt.roi[0], opt.roi[1], opt.roi[2], opt.roi[3]};
  if (opt.alt_range.size() == 2) options.h_min = opt.alt_range[0], options.h_max = opt.alt_range[1];
  if (!opt.dem.empty()) {
    const rectify::Rectification probe = rectify::rpc_rectification(pair, options);
    std::tie(options.h_min, options.h_max) =
        rectify::dem_altitude_range(opt.dem, pair.left_rpc, probe.roi);
  }
  const rectify::WarpMode mode = rectify::parse_warp_mode(opt.warp);

  const auto progress = ctx.progress();
  const rectify::PreliminaryWarp preliminary = [&](const rectify::Rectification& r) {
    return std::pair{
        rectify::warp_file(opt.left, r.h_left, r.width, r.height, rectify::WarpMode::Float),
        rectify::warp_file(opt.right, r.h_right, r.width, r.height, rectify::WarpMode::Float)};
  };
  match::MatchStats stats;
  const rectify::Rectification r = rectify::rectify_pair(
      pair, options, preliminary, make_matcher(opt, stats), ctx.execution(progress.get()));
  if (!r.fallback.empty())
    std::cerr << "warning: " << opt.left << " / " << opt.right << ": " << r.fallback << '\n';

  rectify::RectifiedPair result{fs::absolute(opt.left),
                                fs::absolute(opt.right),
                                out / "left.tif",
                                out / "right.tif",
                                pair,
                                r,
                                mode,
                                opt.matcher,
                                match::to_json(stats)};
  write_rectified(result.left_image,
                  rectify::warp_file(opt.left, r.h_left, r.width, r.height, mode), mode,
                  opt.creation_options);
  write_rectified(result.right_image,
                  rectify::warp_file(opt.right, r.h_right, r.width, r.height, mode), mode,
                  opt.creation_options);
  const nlohmann::json params = {{"roi_margin_px", options.roi_margin_px},
                                 {"virtual_grid", options.virtual_grid},
                                 {"polarity_probe_m", options.polarity_probe_m},
                                 {"margin_px", options.margin_px},
                                 {"quantile", options.quantile},
                                 {"vertical_gate_px", options.vertical_gate_px},
                                 {"min_matches", options.min_matches},
                                 {"range_margin", options.range_margin},
                                 {"matcher", opt.matcher},
                                 {"model", opt.model},
                                 {"warp", opt.warp},
                                 {"dem", opt.dem}};
  rectify::write_rectification(out / "rect.json", result, params,
                               {ctx.tool_name(), cli::tool_version(), ctx.command_line(), ""});
  if (!ctx.quiet())
    std::cerr << "rectified " << r.width << "x" << r.height << ", disparity [" << r.d_min << ", "
              << r.d_max << "], " << r.matches_used << "/" << r.matches_found
              << " matches, |vL-vR| median " << r.after.median << " px after s = " << r.vertical_s
              << (r.flipped ? ", flipped" : "") << '\n';
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"rpc-rectify",
       "Rectify a pair of RPC images for stereo matching, safely for images taken months apart: "
       "virtual RPC matches give an affine epipolar geometry, rectifying similarities and a shear "
       "at the mean altitude; both images are mirrored if needed so that disparity grows with "
       "altitude; sparse matches on a preliminary warp then give a robust translation (minimum "
       "disparity = --margin at the --quantile of the matches) and the vertical correction "
       "s = median(vL - vR). With fewer than --min-matches matches the disparity range comes from "
       "the altitude range and this is reported. Writes left.tif, right.tif and rect.json into -o.",
       "rpc-rectify img_01.tif img_02.tif -o rect --roi 150 150 700 700\n"
       "  rpc-rectify winter.tif summer.tif -o pair --alt-range -40 60 --warp paper"});
  Options opt;
  CLI::App& app = tool.app();
  app.add_option("LEFT", opt.left, "Left (reference) image")->required()->check(CLI::ExistingFile);
  app.add_option("RIGHT", opt.right, "Right image")->required()->check(CLI::ExistingFile);
  app.add_option("-o,--out", opt.out_dir, "Output folder (created)")->required();
  app.add_option("--left-rpc", opt.left_rpc,
                 "RPC file of the left image (default: its RPC metadata)");
  app.add_option("--right-rpc", opt.right_rpc, "RPC file of the right image");
  app.add_option("--roi", opt.roi, "ROI in left-image pixels: X Y W H (default: the overlap)")
      ->expected(4);
  app.add_option("--roi-margin", opt.rect.roi_margin_px, "Grow the ROI by this many pixels")
      ->capture_default_str();
  app.add_option("--alt-range", opt.alt_range, "Altitude range MIN MAX (m, ellipsoidal)")
      ->expected(2);
  app.add_option("--dem", opt.dem, "DEM GeoTIFF giving the altitude range over the ROI (±100 m)")
      ->check(CLI::ExistingFile);
  app.add_option("--margin", opt.rect.margin_px, "Minimum disparity after the translation (px)")
      ->capture_default_str();
  app.add_option("--quantile", opt.rect.quantile, "Quantile of uL - uR that gets --margin")
      ->capture_default_str();
  app.add_option("--vertical-gate", opt.rect.vertical_gate_px,
                 "Drop matches this far from the median vL - vR (px)")
      ->capture_default_str();
  app.add_option("--min-matches", opt.rect.min_matches,
                 "Fewer usable matches: altitude-range fallback")
      ->capture_default_str();
  app.add_option("--matcher", opt.matcher, "sift, akaze or disk-lightglue")
      ->check(CLI::IsMember({"sift", "akaze", "disk-lightglue"}))
      ->capture_default_str();
  app.add_option("--model", opt.model, "Learned matcher model file (disk-lightglue)");
  app.add_option("--warp", opt.warp,
                 "float (bicubic, NaN outside) or paper (bilinear, 0 outside, 8-bit)")
      ->check(CLI::IsMember({"float", "paper"}))
      ->capture_default_str();
  app.add_option("--virtual-grid", opt.rect.virtual_grid, "Virtual RPC matches per axis")
      ->capture_default_str();
  tool.add_creation_options(opt.creation_options);
  return tool.run(argc, argv, [&](const cli::Context& ctx) { return run(opt, ctx); });
}
