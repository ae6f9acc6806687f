// Pair labelling: acquisition dates, the circular day distance, the screens, and whole runs on
// synthetic synchronic and diachronic pairs.

#include "diastereo/match/pair_classify.hpp"

#include <gtest/gtest.h>

#include "diastereo/io/dates.hpp"
#include "diastereo/synth/synth_scene.hpp"
#include "support/test_support.hpp"

namespace diastereo::match {
namespace {

namespace fs = std::filesystem;
using diastereo::test::error_from;
using diastereo::test::ScratchDir;
using diastereo::test::write_text;
using io::acquisition_date_from_image;
using io::AcquisitionDate;
using io::CalendarDate;

TEST(PairLabels, FollowTheDatesAndTheScreenOfTheRule) {
  PairScreenOptions test, train, none;
  train.rule = ScreenRule::Train;
  none.rule = ScreenRule::None;
  // days, matches → test / train / none
  struct Case {
    int days, matches;
    PairLabel test, train, none;
  };
  const auto S = PairLabel::Synchronic, D = PairLabel::Diachronic, X = PairLabel::Discarded;
  for (const Case& c : {Case{30, 40, S, S, S}, Case{30, 39, X, S, S}, Case{31, 39, D, D, D},
                        Case{31, 40, X, X, D}, Case{0, 500, S, S, S}, Case{182, 0, D, D, D}}) {
    EXPECT_EQ(label_pair(c.days, c.matches, test), c.test) << c.days << " " << c.matches;
    EXPECT_EQ(label_pair(c.days, c.matches, train), c.train) << c.days << " " << c.matches;
    EXPECT_EQ(label_pair(c.days, c.matches, none), c.none) << c.days << " " << c.matches;
  }
}

TEST(PairLists, AllAndConsecutive) {
  using P = std::vector<std::pair<std::size_t, std::size_t>>;
  EXPECT_EQ(all_pairs(3), (P{{0, 1}, {0, 2}, {1, 2}}));
  EXPECT_EQ(consecutive_pairs(4), (P{{0, 1}, {2, 3}}));
  EXPECT_EQ(error_from([] { consecutive_pairs(3); }).kind(), ErrorKind::Usage);
  ScratchDir dir;
  write_text(dir / "pairs.csv", "left,right\nx/a.tif,c.tif\nb.tif, a.tif\n");
  std::vector<std::string> images = {"x/a.tif", "x/b.tif"};
  EXPECT_EQ(read_pairs_csv(dir / "pairs.csv", images), (P{{0, 2}, {1, 0}}));
  EXPECT_EQ(images.back(), "c.tif");
  write_text(dir / "bad.csv", "left,right\na.tif\n");
  const Error e = error_from([&] { read_pairs_csv(dir / "bad.csv", images); });
  EXPECT_NE(std::string(e.what()).find("bad.csv:2"), std::string::npos) << e.what();
}

// A small version of a synthetic preset (128 m, 256 × 256 views).
fs::path write_small(const std::string& preset, const fs::path& dir) {
  synth::DatasetSpec spec = synth::preset_spec(preset);
  spec.scene.size_m = 128;
  for (synth::ViewSpec& v : spec.views) v.width = v.height = 256;
  synth::write_dataset(spec, {dir, false, false, "plain", "SYN_001", {}},
                       {"test", "0", "test", "2000-01-01T00:00:00Z"}, {});
  return dir;
}

TEST(AcquisitionDate, ComesFromTheImageOrTheImdBesideIt) {
  ScratchDir dir;
  write_small("synchronic", dir.path());
  const std::optional<AcquisitionDate> tiff = acquisition_date_from_image(dir / "left.tif");
  ASSERT_TRUE(tiff);
  EXPECT_EQ(tiff->date, (CalendarDate{2015, 10, 15}));
  EXPECT_EQ(tiff->source, "TIFFTAG_DATETIME");
  write_text(dir / "left.IMD",
             "version = \"AA\";\nBEGIN_GROUP = IMAGE_1\n\tfirstLineTime = 2014-11-20T16:32:45.1Z;\n"
             "\tfirstLineTime = 2013-01-01T00:00:00Z;\nEND_GROUP = IMAGE_1\n");
  const std::optional<AcquisitionDate> imd = acquisition_date_from_image(dir / "left.tif");
  EXPECT_EQ(imd->date, (CalendarDate{2014, 11, 20}));
  EXPECT_EQ(imd->source, "left.IMD firstLineTime");
}

std::vector<CalendarDate> image_dates(const std::vector<std::string>& images) {
  std::vector<CalendarDate> out;
  for (const std::string& image : images) out.push_back(acquisition_date_from_image(image)->date);
  return out;
}

TEST(ClassifyPairs, SyntheticSynchronicAndDiachronicPairsGetTheirLabels) {
  ScratchDir sync_dir, dia_dir;
  write_small("synchronic", sync_dir / "s");
  write_small("diachronic", dia_dir / "d");
  const std::vector<std::string> images = {
      (sync_dir / "s/left.tif").string(), (sync_dir / "s/right.tif").string(),
      (dia_dir / "d/winter.tif").string(), (dia_dir / "d/summer.tif").string()};
  const std::vector<PairRow> rows =
      classify_pairs(images, image_dates(images), consecutive_pairs(4), {});
  ASSERT_EQ(rows.size(), 2u);
  std::printf("synchronic: %d SIFT matches, diachronic: %d\n", rows[0].sift_matches,
              rows[1].sift_matches);
  // Same day, same sun: many matches. Snow in January against summer: 169 days, few matches.
  EXPECT_GE(rows[0].sift_matches, 40);
  EXPECT_LT(rows[1].sift_matches, 40);
  EXPECT_EQ(pair_rows_csv(rows), "left,right,days,sift_matches,label\n" + images[0] + "," +
                                     images[1] + ",0," + std::to_string(rows[0].sift_matches) +
                                     ",synchronic\n" + images[2] + "," + images[3] + ",169," +
                                     std::to_string(rows[1].sift_matches) + ",diachronic\n");
  // The count is deterministic, so the CSV is too.
  EXPECT_EQ(classify_pairs(images, image_dates(images), consecutive_pairs(4), {}), rows);
  // Across presets (the same town in October against January and July): 98 days both; the
  // test screen keeps such a pair as diachronic only below 40 matches.
  const std::vector<PairRow> cross =
      classify_pairs(images, image_dates(images), {{0, 2}, {1, 3}}, {});
  for (const PairRow& r : cross) {
    EXPECT_EQ(r.days, 98);
    EXPECT_EQ(r.label, r.sift_matches < 40 ? PairLabel::Diachronic : PairLabel::Discarded);
  }
  std::printf("October against January: %d matches, against July: %d\n", cross[0].sift_matches,
              cross[1].sift_matches);
}

}  // namespace
}  // namespace diastereo::match
