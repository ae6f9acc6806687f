// pair-classify: label image pairs synchronic / diachronic from their acquisition dates, with
// the paper's SIFT match count as the hard-pair screen.

#include <iostream>

#include "diastereo/cli/options.hpp"
#include "diastereo/cli/tool.hpp"
#include "diastereo/match/options.hpp"
#include "diastereo/match/pair_classify.hpp"

namespace {

using namespace diastereo;
using nlohmann::json;

int run(const match::PairClassifyJob& job, const cli::Context& ctx) {
  const auto progress = ctx.progress();
  const json doc = match::run_pair_classify(job, ctx.provenance(), ctx.execution(progress.get()));
  if (!ctx.quiet())
    std::cerr << doc["counts"]["synchronic"].get<int>() + doc["counts"]["diachronic"].get<int>() +
                     doc["counts"]["discarded"].get<int>()
              << " pairs: " << doc["counts"]["synchronic"] << " synchronic, "
              << doc["counts"]["diachronic"] << " diachronic, " << doc["counts"]["discarded"]
              << " discarded by the " << match::to_string(job.screen.rule) << " screen\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"pair-classify",
       "Label image pairs synchronic or diachronic as the paper does: by the circular "
       "day-of-year distance of their acquisition dates (more than --max-days apart, year "
       "ignored: diachronic), screened by the number of OpenCV SIFT matches (FLANN KD-tree, "
       "ratio 0.6, F-RANSAC 0.3 px). With the test screen (default) synchronic pairs need at "
       "least --min-matches matches and diachronic pairs fewer; pairs that fail are labelled "
       "discarded. Dates come from --dates, a DigitalGlobe .IMD beside the image "
       "(firstLineTime), NITF_IDATIM or TIFFTAG_DATETIME. Writes "
       "left,right,days,sift_matches,label as CSV with a JSON sidecar.",
       "pair-classify views/*.tif -o pairs.csv\n"
       "  pair-classify a.tif b.tif c.tif d.tif --pairs given --screen none -o pairs.csv\n"
       "  pair-classify --pair-file pairs_in.csv --pairs given --dates dates.csv -o pairs.csv"});
  match::PairClassifyJob opt;
  CLI::App& app = tool.app();
  app.add_option("IMAGES", opt.images, "Images (shell globs are fine)");
  app.add_option("-o,--output", opt.output, "Output CSV (+ .json sidecar)")->required();
  app.add_option("--pairs", opt.pairs,
                 "all: every unordered pair; given: the images two by two, or --pair-file")
      ->check(CLI::IsMember({"all", "given"}))
      ->capture_default_str();
  app.add_option("--pair-file", opt.pair_file,
                 "CSV of pairs with the header left,right (implies --pairs given)");
  app.add_option("--dates", opt.dates_file,
                 "CSV image,datetime; overrides the dates found in the images");
  cli::add_options(app, match::pair_screen_options(), opt.screen);
  return tool.run(argc, argv, [&](const cli::Context& ctx) { return run(opt, ctx); });
}
