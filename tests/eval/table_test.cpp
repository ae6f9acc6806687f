// eval-table's aggregation on hand-made records: exact medians, means and stds, exclusions.

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/eval/eval_table.hpp"
#include "support/test_support.hpp"

namespace diastereo::eval {
namespace {

using diastereo::test::ScratchDir;

PairRecord rec(const std::string& method, const std::string& aoi, const std::string& split,
               std::optional<double> mae, const std::string& status = "ok") {
  PairRecord r;
  r.labels = {method, "DFC2019", aoi, split, ""};
  for (const GtVariant& v : gt_variants()) r.mae[v.name] = mae, r.status[v.name] = status;
  return r;
}

TEST(Table, MedianPerAoiThenMeanAndStdOverAois) {
  std::vector<PairRecord> r = {
      rec("sgm", "OMA_247", "diachronic", 1.0),
      rec("sgm", "OMA_247", "diachronic", 3.0),
      rec("sgm", "OMA_247", "diachronic", 10.0),  // median 3
      rec("sgm", "OMA_331", "diachronic", 2.0),
      rec("sgm", "OMA_331", "diachronic", 4.0),                              // 3
      rec("sgm", "OMA_084", "diachronic", 6.0),                              // 6
      rec("sgm", "OMA_084", "diachronic", std::nullopt, "no_valid_pixels"),  // excluded
      rec("sgm", "OMA_084", "diachronic", 99.0, "error"),                    // excluded
      rec("monster", "OMA_247", "synchronic", 0.5)};
  const std::vector<Table> tables = aggregate(r, {});
  ASSERT_EQ(tables.size(), 3u);
  const Table& t = tables[0];
  EXPECT_EQ(t.variant, "raw");
  EXPECT_EQ(t.methods, (std::vector<std::string>{"sgm", "monster"}));
  EXPECT_EQ(t.columns, (std::vector<std::string>{"DFC2019 diachronic", "DFC2019 synchronic"}));
  const TableCell& c = t.cells.at({"sgm", "DFC2019 diachronic"});
  ASSERT_EQ(c.aois.size(), 3u);
  EXPECT_EQ(c.aois[0].aoi, "OMA_084");
  EXPECT_DOUBLE_EQ(c.aois[0].median, 6.0);
  EXPECT_DOUBLE_EQ(c.aois[1].median, 3.0);  // OMA_247: 1, 3, 10
  EXPECT_DOUBLE_EQ(c.aois[2].median, 3.0);  // OMA_331: (2 + 4) / 2
  EXPECT_EQ(c.pairs_used, 6);
  EXPECT_EQ(c.pairs_excluded, 2);
  EXPECT_DOUBLE_EQ(*c.mean, 4.0);
  EXPECT_DOUBLE_EQ(*c.std, std::sqrt(2.0));  // ddof 0: ((2² + 1 + 1) / 3)^½
  const std::vector<Table> sample = aggregate(r, {1, 2});
  EXPECT_DOUBLE_EQ(*sample[0].cells.at({"sgm", "DFC2019 diachronic"}).std, std::sqrt(3.0));
  // One AOI: std 0 with ddof 0, undefined with ddof 1.
  EXPECT_DOUBLE_EQ(*t.cells.at({"monster", "DFC2019 synchronic"}).std, 0.0);
  EXPECT_FALSE(sample[0].cells.at({"monster", "DFC2019 synchronic"}).std.has_value());

  const std::string md = tables_markdown(tables, {});
  EXPECT_NE(md.find("| sgm | 4.00 ± 1.41 | – |"), std::string::npos) << md;
  EXPECT_NE(md.find("| monster | – | 0.50 ± 0.00 |"), std::string::npos) << md;
  EXPECT_NE(md.find("3 AOIs, 6 pairs used, 2 excluded"), std::string::npos) << md;
  const std::string csv = tables_csv(tables);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "variant,method,DFC2019 diachronic mean,DFC2019 diachronic std,DFC2019 diachronic "
            "aois,DFC2019 diachronic pairs_used,DFC2019 diachronic pairs_excluded,DFC2019 "
            "synchronic mean,DFC2019 synchronic std,DFC2019 synchronic aois,DFC2019 synchronic "
            "pairs_used,DFC2019 synchronic pairs_excluded");
  EXPECT_NE(csv.find("\nraw,sgm,4,1.4142135623730951,3,6,2,,,0,0,0\n"), std::string::npos) << csv;
}

// The reference's summary.csv: model, pair_id, aoi, ..., mae, mae_filtered, mae_no_water, status.
TEST(Table, ReadsTheReferenceSummaryCsv) {
  ScratchDir dir;
  diastereo::test::write_text(
      dir / "summary.csv",
      "model,pair_id,aoi,left_path,mae,mae_filtered,mae_no_water,status,error\n"
      "monster,a-b,OMA_247,\"x,y.iio\",1.500000,1.250000,1.400000,ok,\n"
      "monster,a-c,OMA_247,p.iio,,,,error,No valid altitude pixels to rasterize.\n"
      "monster,d-e,OMA_331,p.iio,2.5,nan,2.0,ok,\n");
  const std::vector<PairRecord> r = read_pair_csv(dir / "summary.csv");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].labels.method, "monster");
  EXPECT_EQ(r[0].labels.pair, "a-b");
  EXPECT_DOUBLE_EQ(*r[0].mae.at("no_trees_water"), 1.25);
  EXPECT_FALSE(r[1].mae.at("raw").has_value());
  EXPECT_EQ(r[1].status.at("raw"), "error");
  EXPECT_FALSE(r[2].mae.at("no_trees_water").has_value());
  const std::vector<Table> t = aggregate(r, {});
  const TableCell& c = t[1].cells.at({"monster", "unknown"});
  EXPECT_EQ(t[1].variant, "no_trees_water");
  EXPECT_EQ(c.pairs_used, 1);
  EXPECT_EQ(c.pairs_excluded, 2);
  diastereo::test::write_text(dir / "bad.csv", "aoi,mae\nOMA_1,abc\n");
  EXPECT_EQ(diastereo::test::error_from([&] { read_pair_csv(dir / "bad.csv"); }).kind(),
            ErrorKind::Input);
  diastereo::test::write_text(dir / "nohead.csv", "pair,value\n");
  EXPECT_EQ(diastereo::test::error_from([&] { read_pair_csv(dir / "nohead.csv"); }).kind(),
            ErrorKind::Input);
}

}  // namespace
}  // namespace diastereo::eval
