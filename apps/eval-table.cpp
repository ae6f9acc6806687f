// eval-table: the paper's table from many eval-mae reports (docs/design/evaluation.md §7.2).

#include <iostream>

#include "diastereo/cli/tool.hpp"
#include "diastereo/eval/eval_table.hpp"

namespace {

using namespace diastereo;

using Options = eval::EvalTableJob;

int run(const Options& o) {
  const std::string markdown = eval::run_eval_table(o);
  if (o.markdown.empty()) std::cout << markdown;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  cli::Tool tool(
      {"eval-table",
       "Aggregates eval-mae reports the paper's way: per method, dataset, split and AOI the "
       "median MAE over its pairs; per method, dataset and split the mean +- std of those AOI "
       "medians (population std, ddof 0, unless --std-ddof 1). Pairs that failed or whose MAE "
       "is undefined are left out and counted. One table per MAE variant (raw, no_trees_water, "
       "no_water), rows = methods, columns = dataset and split. Inputs: report.json files, "
       "folders searched for them, or CSV tables (the reference's summary.csv works).",
       "eval-table runs/ --markdown table.md --csv table.csv\n"
       "  eval-table summary.csv"});
  Options o;
  CLI::App& app = tool.app();
  tool.add_input("INPUTS", o.inputs, "report.json files, folders of them, or CSV tables", true);
  app.add_option("--markdown", o.markdown, "Write the Markdown tables here (default: stdout)");
  app.add_option("--csv", o.csv, "Write the tables as CSV");
  app.add_option("--aoi-csv", o.aoi_csv, "Write the per-AOI medians as CSV");
  app.add_option("--std-ddof", o.table.std_ddof, "0: population std (numpy), 1: sample std")
      ->check(CLI::IsMember({0, 1}))
      ->capture_default_str();
  app.add_option("--decimals", o.table.decimals, "Decimals in the Markdown cells")
      ->check(CLI::Range(0, 9))
      ->capture_default_str();
  return tool.run(argc, argv, [&](const cli::Context&) { return run(o); });
}
