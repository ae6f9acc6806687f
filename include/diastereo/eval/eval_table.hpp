#pragma once
// eval-table as a library: the paper's aggregation of per-pair DSM MAEs (docs/design/evaluation.md
// §7.2). Per method, dataset, split and AOI: the median MAE over its pairs; per method, dataset and
// split: the mean ± standard deviation of those AOI medians (ddof 0 by default, numpy's
// np.std; 1 gives the sample std). Pairs whose variant status is not "ok" or whose MAE is
// missing are left out and counted. One table per MAE variant: rows = methods, columns =
// "dataset split".

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "diastereo/eval/eval_mae.hpp"

namespace diastereo::eval {

struct PairRecord {
  EvalLabels labels;
  std::map<std::string, std::optional<double>> mae;  // variant name → MAE (empty: undefined)
  std::map<std::string, std::string> status;         // variant name → status
  std::string source;                                // file (and CSV line) it came from
};

// report.json files (sidecar kind "evaluation"), folders (every *.json of that kind below,
// other JSON ignored) and CSV tables with a header naming aoi and at least one MAE column
// (raw / no_trees_water / no_water, or the reference's mae / mae_filtered / mae_no_water;
// optional method or model, dataset, split, pair or pair_id, status). Error(Input) naming the
// file and line otherwise.
std::vector<PairRecord> read_pair_records(const std::vector<std::filesystem::path>& inputs);
std::vector<PairRecord> read_pair_csv(const std::filesystem::path& csv);

struct AoiMedian {
  std::string aoi;
  double median = 0;
  int pairs = 0;
};

struct TableCell {
  std::vector<AoiMedian> aois;  // sorted by AOI name
  int pairs_used = 0, pairs_excluded = 0;
  std::optional<double> mean, std;  // empty without any AOI
};

struct Table {
  std::string variant;
  std::vector<std::string> methods;  // rows, in order of first appearance
  std::vector<std::string> columns;  // "dataset split", in order of first appearance
  std::map<std::pair<std::string, std::string>, TableCell> cells;  // (method, column)
};

struct TableOptions {
  int std_ddof = 0;
  int decimals = 2;
};

std::vector<Table> aggregate(const std::vector<PairRecord>& records, const TableOptions& options);

// The paper's layout: per variant a Markdown table, cells "mean ± std", with the AOI and pair
// counts and the exclusions under it.
std::string tables_markdown(const std::vector<Table>& tables, const TableOptions& options);
// One row per (variant, method); per column: mean, std, AOIs, pairs used, pairs excluded.
std::string tables_csv(const std::vector<Table>& tables);
// One row per (variant, method, column, AOI): the median and its pair count.
std::string aoi_medians_csv(const std::vector<Table>& tables);

// eval-table's job: the reports (files, folders, CSV tables) and where the tables go.
struct EvalTableJob {
  std::vector<std::filesystem::path> inputs;
  std::filesystem::path markdown, csv, aoi_csv;  // empty: not written (markdown: returned only)
  TableOptions table;
};

// Reads the records, aggregates them and writes the tables asked for; returns the markdown.
// Error(Input) when the inputs hold no evaluation report.
std::string run_eval_table(const EvalTableJob& job);

}  // namespace diastereo::eval
