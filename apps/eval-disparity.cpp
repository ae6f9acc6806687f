// eval-disparity: disparity EPE, RMSE and good@1/3/5 px, the paper's aerial protocol.

#include <iomanip>
#include <iostream>

#include "diastereo/cli/tool.hpp"
#include "diastereo/eval/eval_disparity.hpp"

namespace {

using namespace diastereo;

struct Options {
  std::vector<std::filesystem::path> preds, gts;
  std::filesystem::path list;
  std::string gt_sign = "same";
  eval::EvalDisparityJob job;
};

int run(Options& o, const cli::Context& ctx) {
  if (o.preds.size() != o.gts.size())
    throw_usage_error("give as many --gt as --pred (", o.preds.size(), " --pred, ", o.gts.size(),
                      " --gt)");
  for (std::size_t i = 0; i < o.preds.size(); ++i)
    o.job.pairs.push_back({o.preds[i], o.gts[i], ""});
  if (!o.list.empty())
    for (eval::DisparityPair& p : eval::read_disparity_pair_list(o.list)) o.job.pairs.push_back(p);
  if (o.job.pairs.empty()) throw_usage_error("give --pred and --gt, or --list");
  o.job.gt.negate = o.gt_sign == "negated";
  const auto progress = ctx.progress("eval-disparity");
  const nlohmann::json doc =
      eval::run_eval_disparity(o.job, ctx.provenance(), ctx.execution(progress.get()));
  if (!ctx.quiet()) {
    const nlohmann::json& g = doc["global"];
    const auto show = [](const nlohmann::json& v) {
      std::ostringstream s;
      if (v.is_null())
        s << "n/a";
      else
        s << std::fixed << std::setprecision(3) << v.get<double>();
      return s.str();
    };
    std::cerr << g["pairs"] << " pairs, " << g["valid_gt_pixels"] << " GT px: EPE "
              << show(g["epe"]) << " px, RMSE " << show(g["rmse"]) << " px, good@1/3/5 "
              << show(g["good1"]) << " / " << show(g["good3"]) << " / " << show(g["good5"]) << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"eval-disparity",
       "Scores predicted disparities against GT disparities (the paper's aerial benchmarks): "
       "EPE, RMSE and good@1/3/5 px over the valid GT pixels, per pair and pooled "
       "(pixel-weighted; the global RMSE is the reference's pixel-weighted mean of per-pair "
       "RMSEs, rmse_pooled beside it). GT: KITTI-style 16-bit PNG (value / 256, 0 invalid) or a "
       "float raster (NaN invalid). A NaN prediction on a valid GT pixel counts as not good and "
       "is left out of EPE / RMSE (coverage says how many). A prediction smaller than its GT is "
       "compared with the GT's centre crop. --gt-nodata and --gt-sign read GT of datasets in "
       "another convention.",
       "eval-disparity --pred disp.tif --gt gt_disp.tif -o metrics.json\n"
       "  eval-disparity --list pairs.csv -o metrics.json --pairs-csv pair_metrics.csv"});
  Options o;
  CLI::App& app = tool.app();
  app.add_option("--pred", o.preds, "Predicted disparity (repeat for several pairs)")
      ->check(CLI::ExistingFile);
  app.add_option("--gt", o.gts, "GT disparity, in the order of --pred")->check(CLI::ExistingFile);
  app.add_option("--list", o.list, "CSV with header pred,gt[,name]")->check(CLI::ExistingFile);
  tool.add_output(o.job.output, "Metrics JSON (sidecar kind disparity_evaluation)");
  app.add_option("--pairs-csv", o.job.pairs_csv,
                 "Per-pair CSV file,epe,rmse,good1,good3,good5,...");
  app.add_option("--gt-nodata", o.job.gt.nodata,
                 "No-data value of GT files that declare none, e.g. -999 (US3D / DFC2019)");
  app.add_option("--gt-sign", o.gt_sign,
                 "same: the GT's right pixel is (u - d, v), as ours; negated: it is (u + d, v)")
      ->check(CLI::IsMember({"same", "negated"}))
      ->default_str("same");
  return tool.run(argc, argv, [&](const cli::Context& ctx) { return run(o, ctx); });
}
