// pair-classify: label image pairs synchronic / diachronic from their acquisition dates, with
// the paper's SIFT match count as the hard-pair screen.

#include <iostream>
#include <optional>

#include "diastereo/cli/options.hpp"
#include "diastereo/cli/tool.hpp"
#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/sidecar.hpp"
#include "diastereo/match/options.hpp"
#include "diastereo/match/pair_classify.hpp"

namespace {

using namespace diastereo;
namespace fs = std::filesystem;
using nlohmann::json;

struct Options {
  std::vector<std::string> images;
  std::string output;
  std::string pairs = "all";
  std::string pair_file;
  std::string dates_file;
  match::PairScreenOptions screen;
};

std::vector<match::AcquisitionDate> resolve_dates(const std::vector<std::string>& images,
                                                  const Options& opt) {
  std::optional<match::DateTable> table;
  if (!opt.dates_file.empty()) table = match::DateTable::read_csv(opt.dates_file);
  std::vector<match::AcquisitionDate> dates;
  for (const std::string& image : images) {
    std::optional<match::AcquisitionDate> found;
    if (table) found = table->find(image);
    if (!found) found = match::acquisition_date_from_image(image);
    if (!found)
      throw_input_error(image,
                        ": no acquisition date (no .IMD with firstLineTime beside it, no "
                        "NITF_IDATIM or TIFFTAG_DATETIME metadata",
                        table ? ", not in " : "", opt.dates_file,
                        "); give it in --dates CSV (image,datetime)");
    dates.push_back(*found);
  }
  return dates;
}

std::vector<std::pair<std::size_t, std::size_t>> resolve_pairs(std::vector<std::string>& images,
                                                               const Options& opt) {
  if (!opt.pair_file.empty()) return match::read_pairs_csv(opt.pair_file, images);
  if (images.size() < 2)
    throw_usage_error("need at least 2 images (or --pair-file), got ", images.size());
  return opt.pairs == "all" ? match::all_pairs(images.size())
                            : match::consecutive_pairs(images.size());
}

json sidecar_json(const fs::path& sidecar, const std::vector<std::string>& images,
                  const std::vector<match::AcquisitionDate>& dates,
                  const std::vector<match::PairRow>& rows, const match::PairScreenOptions& o,
                  const Options& opt, const cli::Context& ctx) {
  json listed = json::array();
  for (std::size_t i = 0; i < images.size(); ++i)
    listed.push_back({{"path", io::path_for_sidecar(sidecar, images[i])},
                      {"date", match::to_iso(dates[i].date)},
                      {"date_source", dates[i].source}});
  const auto stored = [&](const std::string& f) {
    return f.empty() ? json() : json(io::path_for_sidecar(sidecar, f));
  };
  const json inputs = {{"images", listed},
                       {"dates_file", stored(opt.dates_file)},
                       {"pair_file", stored(opt.pair_file)}};
  json params = match::pair_screen_options().params(o);
  params["pairs"] = opt.pair_file.empty() ? opt.pairs : "given";
  params["detector"] = "sift";
  params["flann"] = {{"trees", 5}, {"checks", 50}};
  params["mutual"] = o.matching.matching.mutual;
  const io::Provenance provenance = ctx.provenance();
  json doc = io::make_sidecar("pair_labels", provenance, inputs, params);
  json counts = {{"synchronic", 0}, {"diachronic", 0}, {"discarded", 0}};
  for (const match::PairRow& r : rows)
    counts[match::to_string(r.label)] = counts[match::to_string(r.label)].get<int>() + 1;
  doc["pairs_file"] = io::path_for_sidecar(sidecar, opt.output);
  doc["counts"] = counts;
  return doc;
}

int run(Options opt, const cli::Context& ctx) {
  const match::PairScreenOptions& options = opt.screen;

  std::vector<std::string> images = opt.images;
  const auto pairs = resolve_pairs(images, opt);
  const std::vector<match::AcquisitionDate> dates = resolve_dates(images, opt);
  std::vector<match::CalendarDate> days;
  for (const match::AcquisitionDate& d : dates) days.push_back(d.date);

  const auto progress = ctx.progress();
  const std::vector<match::PairRow> rows =
      match::classify_pairs(images, days, pairs, options, ctx.execution(progress.get()));

  io::write_file_atomically(opt.output, match::pair_rows_csv(rows));
  const fs::path sidecar = io::sidecar_path_for(opt.output);
  const json doc = sidecar_json(sidecar, images, dates, rows, options, opt, ctx);
  io::write_sidecar(sidecar, doc);
  if (!ctx.quiet())
    std::cerr << rows.size() << " pairs: " << doc["counts"]["synchronic"] << " synchronic, "
              << doc["counts"]["diachronic"] << " diachronic, " << doc["counts"]["discarded"]
              << " discarded by the " << match::to_string(options.rule) << " screen\n";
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
  Options opt;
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
