// The LibTorch-free parts of the stereo runner: MonSter's input preparation
// (docs/design/monster-contract.md §2.2), the centred replicate padding, the tile plan and its
// blending weights, the centre crop.
#include "diastereo/stereo_net/prepare.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "diastereo/net/error.hpp"
#include "diastereo/stereo_net/tiles.hpp"

namespace diastereo::stereo_net {
namespace {

using diastereo::net::NetError;
using diastereo::net::NetErrorKind;

PlanarImage image(int w, int h, int c, float (*value)(int, int, int)) {
  PlanarImage p{w, h, c, {}};
  for (int k = 0; k < c; ++k)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) p.data.push_back(value(x, y, k));
  return p;
}

StereoMetadata monster() {
  StereoMetadata m;
  m.architecture = "monster", m.output = "disparity";
  return m;
}

TEST(StereoPrepare, EightBitImageWithMaximum255IsKeptAsIs) {
  const PlanarImage p = image(7, 5, 1, [](int x, int y, int) { return float(x * 30 + y + 10); });
  PlanarImage q = p;
  q.data[3] = 255.f;
  NormalizationStats s;
  const PlanarImage out = prepare_image(q, monster(), {}, &s);
  EXPECT_EQ(s.rule, "divide-255");
  ASSERT_EQ(out.channels, 3);  // pan copied to 3 channels
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < 35; ++i) EXPECT_FLOAT_EQ(out.data[c * 35 + i], q.data[i]) << i;
}

// Maximum 254, not exactly 255: min–max over the whole image (×255), NaN counted as 0 first.
TEST(StereoPrepare, OtherRangesAreStretchedByTheGlobalMinMaxWithNanAsZero) {
  PlanarImage p = image(4, 3, 3, [](int x, int y, int c) { return float(100 + 10 * x + y + c); });
  p.data[5] = NAN;
  NormalizationStats s;
  const PlanarImage out = prepare_image(p, monster(), {}, &s);
  EXPECT_EQ(s.rule, "min-max");
  EXPECT_EQ(s.low, 0.0);     // the NaN became 0 before the statistics
  EXPECT_EQ(s.high, 134.0);  // 100 + 30 + 2 + 2 (band 2), over all channels together
  EXPECT_FLOAT_EQ(out.data[5], 0.f);
  EXPECT_NEAR(out.data[0], 100.0 / 134.0 * 255.0, 1e-4);   // band 0, (0, 0)
  EXPECT_NEAR(out.data[2 * 12 + 11], 255.0, 1e-4);         // band 2, (3, 2): the maximum
  EXPECT_NEAR(out.data[12], 101.0 / 134.0 * 255.0, 1e-4);  // channel order kept
}

TEST(StereoPrepare, MultispectralKeepsTheFirstThreeBandsAndTwoBandsAreRefused) {
  const PlanarImage p = image(2, 2, 4, [](int, int, int c) { return float(c * 50 + 1); });
  const PlanarImage out = prepare_image(p, monster(), {});
  EXPECT_EQ(out.channels, 3);
  EXPECT_NEAR(out.data[8], 255.0, 1e-4);  // band 2 (101) is the maximum of the first three
  const PlanarImage two = image(2, 2, 2, [](int, int, int) { return 1.f; });
  try {
    prepare_image(two, monster(), {});
    FAIL() << "a 2-band image was accepted";
  } catch (const NetError& e) {
    EXPECT_EQ(e.kind(), NetErrorKind::Input);
  }
}

TEST(StereoPrepare, PercentileStretchClipsTheTails) {
  const Normalization n = parse_normalization("percentile:10,90");
  EXPECT_EQ(n.rule, Normalization::Rule::Percentile);
  // 0..100 over 101 pixels: the 10th and 90th percentiles are 10 and 90.
  const PlanarImage p = image(101, 1, 1, [](int x, int, int) { return float(x); });
  NormalizationStats s;
  const PlanarImage out = prepare_image(p, monster(), n, &s);
  EXPECT_EQ(s.low, 10.0);
  EXPECT_EQ(s.high, 90.0);
  EXPECT_FLOAT_EQ(out.data[5], 0.f);
  EXPECT_FLOAT_EQ(out.data[50], 127.5f);
  EXPECT_FLOAT_EQ(out.data[95], 255.f);
  for (const char* bad : {"percentile:99,1", "percentile:1", "percentile:a,b", "minmax"})
    EXPECT_THROW(parse_normalization(bad), NetError) << bad;
}

// InputPadder(mode="sintel"): left = ⌊pw/2⌋, top = ⌊ph/2⌋, edge pixels replicated.
TEST(StereoPrepare, PaddingIsCentredAndReplicatesTheEdges) {
  const PlanarImage p = image(50, 40, 1, [](int x, int y, int) { return float(1000 * y + x); });
  const PlanarImage out = pad_window(p, {0, 0, 50, 40}, 64, 64);
  ASSERT_EQ(out.width, 64);
  ASSERT_EQ(out.height, 64);
  EXPECT_EQ(out.at(0, 7, 12), p.at(0, 0, 0));     // 14 px → 7 left; 24 px → 12 on top
  EXPECT_EQ(out.at(0, 56, 51), p.at(0, 49, 39));  // last pixel at 7 + 49, 12 + 39
  EXPECT_EQ(out.at(0, 0, 0), p.at(0, 0, 0));      // replicated corner
  EXPECT_EQ(out.at(0, 63, 30), p.at(0, 49, 18));  // replicated right edge, row 30 − 12
  const PlanarImage window = pad_window(p, {10, 5, 20, 20}, 32, 32);
  EXPECT_EQ(window.at(0, 6, 6), p.at(0, 10, 5));  // a window pads around its own edges
  EXPECT_EQ(window.at(0, 0, 31), p.at(0, 10, 24));
}

TEST(StereoTiles, ImagesThatFitUseTheSmallestShapeAndLargerOnesOverlappingTiles) {
  StereoMetadata m = monster();
  m.shapes = {{64, 64, "forward_64x64"}, {128, 96, "forward_96x128"}};
  const std::vector<Tile> one = plan_tiles(m, 100, 80, {});
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].shape.method, "forward_96x128");
  EXPECT_EQ(one[0].pad_left, 14);
  EXPECT_EQ(one[0].pad_top, 8);

  // overlap 16 and disparities up to 16 px: neighbours share at least 32 px along x.
  const std::vector<Tile> tiles = plan_tiles(m, 300, 90, {std::nullopt, 16, 16});
  ASSERT_EQ(tiles.size(), 3u);  // ⌈(300 − 32)/(128 − 32)⌉
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    EXPECT_EQ(tiles[i].window.width, 128);
    EXPECT_EQ(tiles[i].window.height, 90);
    EXPECT_EQ(tiles[i].shape.method, "forward_96x128");
    if (i > 0) {
      EXPECT_GE(tiles[i - 1].window.x + 128 - tiles[i].window.x, 32);
    }
  }
  EXPECT_EQ(tiles.back().window.x + 128, 300);

  // Every pixel gets some weight; the inner left side of a tile starts with `reach` px of zero.
  std::vector<double> total(300 * 90, 0.0);
  for (const Tile& t : tiles) {
    const std::vector<float> w = tile_weights(t, 300, 90, 16, 16);
    for (int y = 0; y < 90; ++y)
      for (int x = 0; x < 128; ++x) total[y * 300 + t.window.x + x] += w[y * 128 + x];
    if (t.window.x > 0) {
      EXPECT_EQ(w[15], 0.f);
      EXPECT_GT(w[16], 0.f);
    }
  }
  for (const double v : total) ASSERT_GT(v, 0.0);
}

TEST(StereoTiles, RefusesATileThatIsNotAnExportedShape) {
  StereoMetadata m = monster();
  m.shapes = {{64, 64, "forward"}};
  try {
    plan_tiles(m, 200, 200, {InputShape{96, 96, ""}, 16});
    FAIL() << "a 96x96 tile was accepted";
  } catch (const NetError& e) {
    EXPECT_EQ(e.kind(), NetErrorKind::Usage);
    EXPECT_NE(std::string(e.what()).find("64x64"), std::string::npos) << e.what();
  }
  EXPECT_THROW(plan_tiles(m, 200, 200, {std::nullopt, 64}), NetError);  // overlap ≥ tile
}

// Disparities up to `reach` px: tiles along x share reach + overlap px, and a range that the
// exported width cannot hold that way is bad input (exit 3), not a usage error.
TEST(StereoTiles, TheDisparityReachWidensTheOverlapAlongXOnly) {
  StereoMetadata m = monster();
  m.shapes = {{128, 128, "forward"}};
  const std::vector<Tile> tiles = plan_tiles(m, 400, 400, {std::nullopt, 16, 80});
  int columns = 0, rows = 0;
  for (const Tile& t : tiles) {
    columns += t.window.y == 0;
    rows += t.window.x == 0;
  }
  EXPECT_EQ(columns, 10);  // 1 + ⌈(400 − 128)/(128 − 96)⌉: 96 px shared along x
  EXPECT_EQ(rows, 4);      // 1 + ⌈(400 − 128)/(128 − 16)⌉: only the overlap along y
  for (std::size_t i = 1; i < tiles.size(); ++i) {
    const Window &t = tiles[i - 1].window, &u = tiles[i].window;
    if (u.y == t.y) {  // neighbours in a row
      EXPECT_GE(t.x + t.width - u.x, 96);
    }
  }
  const std::vector<float> w = tile_weights(tiles[1], 400, 400, 16, 80);
  EXPECT_EQ(w[79], 0.f);  // row 0 of the second column: its match may lie left of the tile
  EXPECT_GT(w[80], 0.f);
  try {
    plan_tiles(m, 400, 400, {std::nullopt, 16, 120});
    FAIL() << "tiles sharing 136 px of 128 were planned";
  } catch (const NetError& e) {
    EXPECT_EQ(e.kind(), NetErrorKind::Input);
    EXPECT_NE(std::string(e.what()).find("export a wider shape"), std::string::npos) << e.what();
  }
}

TEST(StereoTiles, CentreCropAsThePaper) {
  const Window w = centre_crop(1500, 900, 1024);
  EXPECT_EQ(w.x, 238);
  EXPECT_EQ(w.y, 0);
  EXPECT_EQ(w.width, 1024);
  EXPECT_EQ(w.height, 900);
}

}  // namespace
}  // namespace diastereo::stereo_net
