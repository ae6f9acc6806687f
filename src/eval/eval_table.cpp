#include "diastereo/eval/eval_table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "diastereo/core/error.hpp"
#include "diastereo/core/statistics.hpp"
#include "diastereo/io/atomic_file.hpp"

namespace diastereo::eval {

namespace {

std::string column_name(const EvalLabels& l) {
  return l.split.empty() || l.split == "unknown" ? l.dataset : l.dataset + " " + l.split;
}

void add_unique(std::vector<std::string>& list, const std::string& s) {
  if (std::find(list.begin(), list.end(), s) == list.end()) list.push_back(s);
}

std::string fixed(double v, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, v);
  return text;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string number(const std::optional<double>& v) {
  if (!v) return "";
  char text[64];
  std::snprintf(text, sizeof text, "%.17g", *v);
  return text;
}

Table aggregate_variant(const std::vector<PairRecord>& records, const std::string& variant,
                        const TableOptions& o) {
  Table t;
  t.variant = variant;
  // (method, column) → aoi → values
  std::map<std::pair<std::string, std::string>, std::map<std::string, std::vector<double>>> values;
  for (const PairRecord& r : records) {
    const auto mae = r.mae.find(variant);
    if (mae == r.mae.end()) continue;  // a CSV without this column
    const std::string col = column_name(r.labels);
    add_unique(t.methods, r.labels.method);
    add_unique(t.columns, col);
    TableCell& cell = t.cells[{r.labels.method, col}];
    const auto st = r.status.find(variant);
    const bool ok = mae->second && st != r.status.end() && st->second == "ok";
    if (!ok) {
      ++cell.pairs_excluded;
      continue;
    }
    ++cell.pairs_used;
    values[{r.labels.method, col}][r.labels.aoi].push_back(*mae->second);
  }
  for (auto& [key, cell] : t.cells) {
    for (const auto& [aoi, v] : values[key])
      cell.aois.push_back({aoi, diastereo::median(v), static_cast<int>(v.size())});
    const int n = static_cast<int>(cell.aois.size());
    if (n == 0) continue;
    double sum = 0;
    for (const AoiMedian& a : cell.aois) sum += a.median;
    const double mean = sum / n;
    double sq = 0;
    for (const AoiMedian& a : cell.aois) sq += (a.median - mean) * (a.median - mean);
    cell.mean = mean;
    if (n - o.std_ddof > 0) cell.std = std::sqrt(sq / (n - o.std_ddof));
  }
  return t;
}

}  // namespace

std::vector<Table> aggregate(const std::vector<PairRecord>& records, const TableOptions& o) {
  if (o.std_ddof != 0 && o.std_ddof != 1) throw_usage_error("std_ddof must be 0 or 1");
  std::vector<Table> tables;
  for (const GtVariant& v : gt_variants()) {
    Table t = aggregate_variant(records, v.name, o);
    if (!t.cells.empty()) tables.push_back(std::move(t));
  }
  return tables;
}

std::string tables_markdown(const std::vector<Table>& tables, const TableOptions& o) {
  std::ostringstream out;
  for (const Table& t : tables) {
    const GtVariant* v = nullptr;
    for (const GtVariant& g : gt_variants())
      if (t.variant == g.name) v = &g;
    out << "### MAE (m), " << t.variant << (v ? std::string(" (") + v->paper_column + ")" : "")
        << "\n\nmean ± std (ddof " << o.std_ddof
        << ") over AOIs of the per-AOI median over pairs\n\n| method |";
    for (const std::string& c : t.columns) out << " " << c << " |";
    out << "\n|---|";
    for (std::size_t i = 0; i < t.columns.size(); ++i) out << "---|";
    out << "\n";
    for (const std::string& m : t.methods) {
      out << "| " << m << " |";
      for (const std::string& c : t.columns) {
        const auto it = t.cells.find({m, c});
        if (it == t.cells.end() || !it->second.mean) {
          out << " – |";
          continue;
        }
        out << " " << fixed(*it->second.mean, o.decimals) << " ± "
            << (it->second.std ? fixed(*it->second.std, o.decimals) : std::string("n/a")) << " |";
      }
      out << "\n";
    }
    out << "\n";
    for (const std::string& m : t.methods)
      for (const std::string& c : t.columns) {
        const auto it = t.cells.find({m, c});
        if (it == t.cells.end()) continue;
        const TableCell& cell = it->second;
        out << "- " << m << ", " << c << ": " << cell.aois.size() << " AOIs, " << cell.pairs_used
            << " pairs used, " << cell.pairs_excluded << " excluded (failed or MAE undefined)\n";
      }
    out << "\n";
  }
  return out.str();
}

std::string tables_csv(const std::vector<Table>& tables) {
  std::vector<std::string> columns;  // one header for every variant: the union of the columns
  for (const Table& t : tables)
    for (const std::string& c : t.columns) add_unique(columns, c);
  std::ostringstream out;
  out << "variant,method";
  for (const std::string& c : columns)
    for (const char* k : {"mean", "std", "aois", "pairs_used", "pairs_excluded"})
      out << "," << csv_field(c + " " + k);
  out << "\n";
  for (const Table& t : tables)
    for (const std::string& m : t.methods) {
      out << t.variant << "," << csv_field(m);
      for (const std::string& c : columns) {
        const auto it = t.cells.find({m, c});
        if (it == t.cells.end()) {
          out << ",,,0,0,0";
          continue;
        }
        const TableCell& cell = it->second;
        out << "," << number(cell.mean) << "," << number(cell.std) << "," << cell.aois.size() << ","
            << cell.pairs_used << "," << cell.pairs_excluded;
      }
      out << "\n";
    }
  return out.str();
}

std::string aoi_medians_csv(const std::vector<Table>& tables) {
  std::ostringstream out;
  out << "variant,method,column,aoi,median_mae,pairs\n";
  for (const Table& t : tables)
    for (const auto& [key, cell] : t.cells)
      for (const AoiMedian& a : cell.aois)
        out << t.variant << "," << csv_field(key.first) << "," << csv_field(key.second) << ","
            << csv_field(a.aoi) << "," << number(a.median) << "," << a.pairs << "\n";
  return out.str();
}

std::string run_eval_table(const EvalTableJob& job) {
  const std::vector<PairRecord> records = read_pair_records(job.inputs);
  if (records.empty()) throw_input_error("no evaluation reports found in the inputs");
  const std::vector<Table> tables = aggregate(records, job.table);
  const std::string markdown = tables_markdown(tables, job.table);
  if (!job.markdown.empty()) io::write_file_atomically(job.markdown, markdown);
  if (!job.csv.empty()) io::write_file_atomically(job.csv, tables_csv(tables));
  if (!job.aoi_csv.empty()) io::write_file_atomically(job.aoi_csv, aoi_medians_csv(tables));
  return markdown;
}

}  // namespace diastereo::eval
