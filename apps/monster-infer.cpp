// monster-infer: dense disparity of a rectified pair (rect.json from rpc-rectify, or two images
// rectified elsewhere) with the MonSter network through LibTorch (docs/monster-infer.md).

#include <iomanip>
#include <iostream>

#include "diastereo/cli/options.hpp"
#include "diastereo/cli/tool.hpp"
#include "diastereo/mask/mask.hpp"
#include "diastereo/stereo/monster_infer.hpp"
#include "diastereo/stereo/options.hpp"

namespace {

using namespace diastereo;

struct Options {
  stereo::MonsterInferJob job;
  std::filesystem::path pair, right;
  std::vector<std::string> left_masks, right_masks;
  std::vector<int> tile, range;
};

int run(Options& opt, const cli::Context& ctx) {
  stereo::MonsterInferJob& job = opt.job;
  if (opt.tile.size() == 2) job.tile = std::array<int, 2>{opt.tile[0], opt.tile[1]};
  if (opt.range.size() == 2) job.range = std::array<int, 2>{opt.range[0], opt.range[1]};
  const std::optional<double> nodata = job.input.nodata;
  job.input = stereo::pair_source(opt.right.empty() ? std::vector{opt.pair}
                                                    : std::vector{opt.pair, opt.right});
  job.input.nodata = nodata;
  job.input.left_masks = mask::parse_mask_arguments(opt.left_masks, "--left-mask");
  job.input.right_masks = mask::parse_mask_arguments(opt.right_masks, "--right-mask");
  const auto progress = ctx.progress("monster-infer");
  const nlohmann::json doc =
      stereo::run_monster_infer(job, ctx.provenance(), ctx.execution(progress.get()));
  if (ctx.quiet()) return 0;
  for (const auto& w : doc["warnings"]) std::cerr << "warning: " << w.get<std::string>() << "\n";
  std::cerr << cli::disparity_summary(doc, " on " + doc["device"].get<std::string>() + " (" +
                                               doc["precision"].get<std::string>() + ", " +
                                               std::to_string(doc["tiles"].size()) + " tile(s))")
            << '\n';
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"monster-infer",
       "Dense disparity of a rectified pair (rect.json from rpc-rectify, or two images of one "
       "size rectified by any other tool: LEFT RIGHT --range MIN MAX) with the MonSter stereo "
       "network (an export of "
       "scripts/export_monster.py, docs/monster.md), run through LibTorch on CUDA or the CPU. "
       "The input is prepared as the paper's evaluation does (NaN -> 0, pan -> 3 channels, "
       "/255 or min-max over the whole image, x255), padded (centred, replicate) to the "
       "smallest exported shape that holds it; larger images are cut into blended tiles of the "
       "largest shape (a deviation from the paper) unless --centre-crop is given. Writes the "
       "disparity (float32, NaN invalid; left (u, v) matches right (u - d, v)) and the sidecar "
       "X.json. Needs a build with LibTorch.",
       "monster-infer rect/rect.json --model monster_1024.pt -o rect/disp.tif\n"
       "  monster-infer rect.json --model m.pt -o disp.tif --device cpu --tile 512 512 "
       "--overlap 128\n"
       "  monster-infer left.tif right.tif --range -40 40 --model m.pt -o disp.tif"});
  Options opt;
  stereo::MonsterInferJob& job = opt.job;
  CLI::App& app = tool.app();
  tool.add_input("PAIR", opt.pair,
                 "rect.json written by rpc-rectify, or the left image of a pair rectified "
                 "elsewhere (then RIGHT follows)");
  app.add_option("RIGHT", opt.right, "The right image, of the left one's size (with PAIR = LEFT)")
      ->check(CLI::ExistingFile);
  tool.add_output(job.output, "Output disparity GeoTIFF");
  cli::add_options(app, stereo::monster_options(), job);
  app.get_option("--model")->required();
  app.add_option("--range", opt.range,
                 "Disparity range MIN MAX (default: rect.json's; needed for LEFT RIGHT)")
      ->expected(2);
  app.add_option("--nodata", job.input.nodata,
                 "No-data value of images that declare none (a declared one always counts)");
  app.add_option(
      "--left-mask", opt.left_masks,
      "Mask of the left image as matched, FILE or FILE:GROW (repeat for several): a "
      "raster of its size (non-zero = excluded) or polygons in its pixels (docs/masks.md)");
  app.add_option("--right-mask", opt.right_masks, "Mask of the right image (as --left-mask)");
  app.add_option("--tile", opt.tile, "Tile W H: one of the export's shapes (default: the largest)")
      ->expected(2);
  tool.add_output_format(job.raster_format);
  return tool.run(argc, argv, [&](const cli::Context& ctx) { return run(opt, ctx); });
}
