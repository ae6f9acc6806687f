#include "diastereo/match/pair_classify.hpp"

#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include "diastereo/core/error.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/match/options.hpp"

namespace diastereo::match {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using IndexPairs = std::vector<std::pair<std::size_t, std::size_t>>;

std::string csv_field(const std::string& value) {
  if (value.find_first_of(",\"\n\r") == std::string::npos) return value;
  std::string quoted = "\"";
  for (char c : value) quoted += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

std::string trimmed(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r\n") - first + 1);
}

// The F-RANSAC inlier count of one pair, as the reference counts it.
int screening_count(const Features& left, const Features& right, const PairMatchOptions& m) {
  const Matches candidates = match_descriptors(left, right, m.matching);
  if (!m.ransac) return static_cast<int>(candidates.size());
  RansacReport report;
  const Matches inliers = keep_fundamental_inliers(candidates, *m.ransac, &report);
  // The reference gets no mask from OpenCV below 7 points and counts 0; we do not run RANSAC
  // below 8 and count 0 as well (far below any threshold, so no label changes).
  return report.applied ? static_cast<int>(inliers.size()) : 0;
}

// The pair after which each image is no longer needed.
std::vector<std::size_t> last_use(std::size_t images, const IndexPairs& pairs) {
  std::vector<std::size_t> last(images, 0);
  for (std::size_t p = 0; p < pairs.size(); ++p) last[pairs[p].first] = last[pairs[p].second] = p;
  return last;
}

std::size_t index_of(const std::string& name, std::vector<std::string>& images) {
  for (std::size_t i = 0; i < images.size(); ++i)
    if (images[i] == name) return i;
  for (std::size_t i = 0; i < images.size(); ++i)
    if (fs::path(images[i]).filename() == fs::path(name).filename()) return i;
  images.push_back(name);
  return images.size() - 1;
}

}  // namespace

const NameTable<ScreenRule>& screen_rule_names() {
  static const NameTable<ScreenRule> names(
      "screen rule",
      {{ScreenRule::Test, "test"}, {ScreenRule::Train, "train"}, {ScreenRule::None, "none"}});
  return names;
}

const NameTable<PairLabel>& pair_label_names() {
  static const NameTable<PairLabel> names("pair label", {{PairLabel::Synchronic, "synchronic"},
                                                         {PairLabel::Diachronic, "diachronic"},
                                                         {PairLabel::Discarded, "discarded"}});
  return names;
}

PairMatchOptions screening_match_options() {
  PairMatchOptions o;
  o.features.method = FeatureMethod::Sift;
  o.matching.ratio = 0.6;
  o.matching.mutual = false;
  o.matching.flann = true;
  o.ransac = RansacOptions{};
  o.ransac->threshold_px = 0.3;
  return o;
}

PairLabel label_pair(int days, int sift_matches, const PairScreenOptions& options) {
  const bool synchronic_dates = days <= options.max_days;
  const bool few_matches = sift_matches < options.min_matches;
  switch (options.rule) {
    case ScreenRule::None: break;
    case ScreenRule::Train:
      if (!synchronic_dates && !few_matches) return PairLabel::Discarded;
      break;
    case ScreenRule::Test:
      if (synchronic_dates == few_matches) return PairLabel::Discarded;
      break;
  }
  return synchronic_dates ? PairLabel::Synchronic : PairLabel::Diachronic;
}

IndexPairs all_pairs(std::size_t count) {
  IndexPairs out;
  for (std::size_t i = 0; i < count; ++i)
    for (std::size_t j = i + 1; j < count; ++j) out.emplace_back(i, j);
  return out;
}

IndexPairs consecutive_pairs(std::size_t count) {
  if (count % 2 != 0)
    throw_usage_error("given pairs take the images two by two, but ", count,
                      " images were listed (an odd count)");
  IndexPairs out;
  for (std::size_t i = 0; i + 1 < count; i += 2) out.emplace_back(i, i + 1);
  return out;
}

std::vector<PairRow> classify_pairs(const std::vector<std::string>& images,
                                    const std::vector<io::CalendarDate>& dates,
                                    const IndexPairs& pairs, const PairScreenOptions& options,
                                    const Execution& execution) {
  if (dates.size() != images.size())
    throw_usage_error(images.size(), " images but ", dates.size(), " dates");
  for (const auto& [a, b] : pairs)
    if (a >= images.size() || b >= images.size() || a == b)
      throw_usage_error("pair (", a, ", ", b, ") does not name two different images of ",
                        images.size());
  const std::vector<std::size_t> last = last_use(images.size(), pairs);
  std::vector<std::unique_ptr<Features>> cache(images.size());
  const auto features = [&](std::size_t i) -> const Features& {
    if (!cache[i])
      cache[i] = std::make_unique<Features>(
          detect_features(read_match_image(images[i]).pixels, options.matching.features));
    return *cache[i];
  };

  ProgressCounter progress(execution.progress_sink(), pairs.size(), "pairs");
  std::vector<PairRow> rows;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const auto [a, b] = pairs[p];
    PairRow row{images[a], images[b], io::circular_day_distance(dates[a], dates[b]), 0,
                PairLabel::Discarded};
    row.sift_matches = screening_count(features(a), features(b), options.matching);
    row.label = label_pair(row.days, row.sift_matches, options);
    rows.push_back(row);
    for (std::size_t i : {a, b})
      if (last[i] == p) cache[i].reset();
    progress.advance();
  }
  return rows;
}

std::string pair_rows_csv(const std::vector<PairRow>& rows) {
  std::string out = "left,right,days,sift_matches,label\n";
  for (const PairRow& r : rows)
    out += cat(csv_field(r.left), ',', csv_field(r.right), ',', r.days, ',', r.sift_matches, ',',
               to_string(r.label), '\n');
  return out;
}

IndexPairs read_pairs_csv(const fs::path& path, std::vector<std::string>& images) {
  std::istringstream in(io::read_file(path));
  std::string line;
  int number = 0;
  bool header_seen = false;
  IndexPairs out;
  while (std::getline(in, line)) {
    ++number;
    line = trimmed(line);
    if (line.empty()) continue;
    const auto comma = line.find(',');
    const std::string first = trimmed(line.substr(0, comma));
    const std::string second = comma == std::string::npos ? "" : trimmed(line.substr(comma + 1));
    if (!header_seen) {
      if (first != "left" || second != "right")
        throw_input_error(path.string(), ":", number, ": expected the header 'left,right', got '",
                          line, "'");
      header_seen = true;
      continue;
    }
    if (first.empty() || second.empty() || second.find(',') != std::string::npos)
      throw_input_error(path.string(), ":", number, ": expected 'left,right', got '", line, "'");
    if (first == second)
      throw_input_error(path.string(), ":", number, ": pairs an image with itself ('", first, "')");
    const std::size_t a = index_of(first, images);
    const std::size_t b = index_of(second, images);
    out.emplace_back(a, b);
  }
  if (!header_seen) throw_input_error(path.string(), ": empty (expected the header 'left,right')");
  return out;
}

namespace {

std::vector<io::AcquisitionDate> resolve_dates(const std::vector<std::string>& images,
                                               const PairClassifyJob& opt) {
  std::optional<io::DateTable> table;
  if (!opt.dates_file.empty()) table = io::DateTable::read_csv(opt.dates_file);
  std::vector<io::AcquisitionDate> dates;
  for (const std::string& image : images) {
    std::optional<io::AcquisitionDate> found;
    if (table) found = table->find(image);
    if (!found) found = io::acquisition_date_from_image(image);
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
                                                               const PairClassifyJob& opt) {
  if (!opt.pair_file.empty()) return read_pairs_csv(opt.pair_file, images);
  if (images.size() < 2)
    throw_usage_error("need at least 2 images (or a pair file), got ", images.size());
  return opt.pairs == "all" ? all_pairs(images.size()) : consecutive_pairs(images.size());
}

json sidecar_json(const fs::path& sidecar, const std::vector<std::string>& images,
                  const std::vector<io::AcquisitionDate>& dates, const std::vector<PairRow>& rows,
                  const PairScreenOptions& o, const PairClassifyJob& opt,
                  const io::Provenance& provenance) {
  json listed = json::array();
  for (std::size_t i = 0; i < images.size(); ++i)
    listed.push_back({{"path", io::path_for_sidecar(sidecar, images[i])},
                      {"date", io::to_iso(dates[i].date)},
                      {"date_source", dates[i].source}});
  const auto stored = [&](const fs::path& f) {
    return f.empty() ? json() : json(io::path_for_sidecar(sidecar, f));
  };
  const json inputs = {{"images", listed},
                       {"dates_file", stored(opt.dates_file)},
                       {"pair_file", stored(opt.pair_file)}};
  json params = pair_screen_options().params(o);
  params["pairs"] = opt.pair_file.empty() ? opt.pairs : "given";
  params["detector"] = "sift";
  params["flann"] = {{"trees", 5}, {"checks", 50}};
  params["mutual"] = o.matching.matching.mutual;
  json doc = io::make_sidecar("pair_labels", provenance, inputs, params);
  json counts = {{"synchronic", 0}, {"diachronic", 0}, {"discarded", 0}};
  for (const PairRow& r : rows)
    counts[to_string(r.label)] = counts[to_string(r.label)].get<int>() + 1;
  doc["pairs_file"] = io::path_for_sidecar(sidecar, opt.output);
  doc["counts"] = counts;
  return doc;
}

}  // namespace

json run_pair_classify(const PairClassifyJob& job, const io::Provenance& provenance,
                       const Execution& execution) {
  pair_screen_options().validate(job.screen);
  std::vector<std::string> images = job.images;
  const auto pairs = resolve_pairs(images, job);
  const std::vector<io::AcquisitionDate> dates = resolve_dates(images, job);
  std::vector<io::CalendarDate> days;
  for (const io::AcquisitionDate& d : dates) days.push_back(d.date);
  const std::vector<PairRow> rows = classify_pairs(images, days, pairs, job.screen, execution);
  io::write_file_atomically(job.output, pair_rows_csv(rows));
  const fs::path sidecar = io::sidecar_path_for(job.output);
  const json doc = sidecar_json(sidecar, images, dates, rows, job.screen, job, provenance);
  io::write_sidecar(sidecar, doc);
  return doc;
}

}  // namespace diastereo::match
