// Reading per-pair results for eval-table: report.json files, folders of them, CSV tables.

#include <algorithm>
#include <cmath>
#include <sstream>

#include "diastereo/core/error.hpp"
#include "diastereo/eval/eval_table.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"
#include "text.hpp"

namespace diastereo::eval {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using detail::lower;

PairRecord record_from_report(const fs::path& path) {
  const json doc = io::read_sidecar(path, kEvaluationKind);
  PairRecord r;
  r.source = path.string();
  r.labels.method = io::sidecar_field<std::string>(doc, "/labels/method", path);
  r.labels.dataset = io::sidecar_field<std::string>(doc, "/labels/dataset", path);
  r.labels.aoi = io::sidecar_field<std::string>(doc, "/labels/aoi", path);
  r.labels.split = io::sidecar_field<std::string>(doc, "/labels/split", path);
  r.labels.pair = io::sidecar_field_or<std::string>(doc, "/labels/pair", path, "");
  for (const GtVariant& v : gt_variants()) {
    const std::string at = std::string("/variants/") + v.name;
    r.status[v.name] = io::sidecar_field<std::string>(doc, at + "/status", path);
    const json::json_pointer p(at + "/mae");
    if (doc.contains(p) && !doc.at(p).is_null())
      r.mae[v.name] = io::sidecar_field<double>(doc, at + "/mae", path);
    else
      r.mae[v.name] = std::nullopt;
  }
  return r;
}

bool is_evaluation_report(const fs::path& path) {
  try {
    return json::parse(io::read_file(path)).value("schema", "") ==
           std::string("diastereo.") + kEvaluationKind;
  } catch (const std::exception&) {
    return false;
  }
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
        fields.back() += '"', ++i;
      else if (c == '"')
        quoted = false;
      else
        fields.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else if (c != '\r') {
      fields.back() += c;
    }
  }
  return fields;
}

std::optional<double> parse_mae(const std::string& text, const fs::path& csv, int line,
                                const std::string& column) {
  const std::string t = lower(text);
  if (t.empty() || t == "nan" || t == "null" || t == "none") return std::nullopt;
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw_input_error(csv.string(), ": line ", line, ", column ", column, ": '", text,
                    "' is not a number (nor empty / nan)");
}

}  // namespace

std::vector<PairRecord> read_pair_csv(const fs::path& csv) {
  std::istringstream in(io::read_file(csv));
  std::string line;
  if (!std::getline(in, line)) throw_input_error(csv.string(), ": empty CSV (no header)");
  const std::vector<std::string> header = split_csv_line(line);
  std::map<std::string, int> col;
  for (std::size_t i = 0; i < header.size(); ++i) col[lower(header[i])] = static_cast<int>(i);
  const auto find = [&](std::initializer_list<const char*> names) {
    for (const char* n : names)
      if (col.count(n)) return col[n];
    return -1;
  };
  const int aoi = find({"aoi"}), method = find({"method", "model"}), dataset = find({"dataset"}),
            split = find({"split"}), pair = find({"pair", "pair_id"}), status = find({"status"});
  std::map<std::string, int> mae_col;
  for (const GtVariant& v : gt_variants()) {
    const int c = find({v.name, v.paper_column});
    if (c >= 0) mae_col[v.name] = c;
  }
  if (aoi < 0 || mae_col.empty())
    throw_input_error(csv.string(),
                      ": the header must name an 'aoi' column and at least one MAE "
                      "column (raw, no_trees_water, no_water or mae, "
                      "mae_filtered, mae_no_water), got '",
                      line, "'");
  std::vector<PairRecord> out;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> f = split_csv_line(line);
    if (f.size() != header.size())
      throw_input_error(csv.string(), ": line ", number, " has ", f.size(), " fields, the header ",
                        header.size());
    PairRecord r;
    r.source = csv.string() + ":" + std::to_string(number);
    const auto get = [&](int c, const char* fallback) {
      return c >= 0 ? f[c] : std::string(fallback);
    };
    r.labels = {get(method, "unknown"), get(dataset, "unknown"), f[aoi], get(split, "unknown"),
                get(pair, "")};
    if (r.labels.aoi.empty()) throw_input_error(csv.string(), ": line ", number, ": empty aoi");
    const std::string st = get(status, "ok");
    for (const auto& [name, c] : mae_col) {
      r.mae[name] = parse_mae(f[c], csv, number, header[c]);
      r.status[name] = st;
    }
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<PairRecord> read_pair_records(const std::vector<fs::path>& inputs) {
  std::vector<PairRecord> out;
  const auto add = [&](std::vector<PairRecord> more) {
    for (PairRecord& r : more) out.push_back(std::move(r));
  };
  for (const fs::path& p : inputs) {
    if (fs::is_directory(p)) {
      std::vector<fs::path> reports;
      for (const auto& e : fs::recursive_directory_iterator(p))
        if (e.is_regular_file() && e.path().extension() == ".json" &&
            is_evaluation_report(e.path()))
          reports.push_back(e.path());
      std::sort(reports.begin(), reports.end());
      for (const fs::path& r : reports) out.push_back(record_from_report(r));
    } else if (lower(p.extension().string()) == ".csv") {
      add(read_pair_csv(p));
    } else {
      out.push_back(record_from_report(p));
    }
  }
  return out;
}

}  // namespace diastereo::eval
