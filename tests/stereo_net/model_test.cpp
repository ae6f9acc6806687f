// The stereo runner against tiny TorchScript networks written here, whose answers are known: a
// constant disparity, echoes of one input channel, the x or y index of the network input, a
// fixed-shape one, several shapes in one file, batch-2 exports. They check the normalisation,
// the channel order, the padding offsets, unpadding, tile seams and the metadata checks.
#include "diastereo/stereo_net/model.hpp"

#include <gtest/gtest.h>
#include <torch/cuda.h>
#include <torch/script.h>

#include <cmath>
#include <functional>
#include <string>

#include "diastereo/net/error.hpp"
#include "support/net_errors.hpp"
#include "support/test_support.hpp"

namespace diastereo::stereo_net {
namespace {

using diastereo::net::NetError;
using diastereo::net::NetErrorKind;

using diastereo::test::mentions;
using diastereo::test::net_error_from;

std::string metadata(const std::string& shapes, const std::string& extra = "") {
  return R"({"version": 1, "architecture": "monster", "output": "disparity", "iterations": 32,
             "max_disp": 192, "channels": 3, "value_range": [0, 255], "device": "cpu")" +
         (shapes.empty() ? "" : ", \"input_shapes\": " + shapes) + extra + "}";
}

const std::string k64 = R"([{"width": 64, "height": 64}])";

std::string constant(double value, const std::string& method = "forward") {
  return "def " + method +
         "(self, image1, image2):\n"
         "    return torch.zeros_like(image1[:, 0:1]) + " +
         std::to_string(value) + "\n";
}

std::string echo(const char* which, int channel) {
  return std::string("def forward(self, image1, image2):\n    return ") + which + "[:, " +
         std::to_string(channel) + ":" + std::to_string(channel + 1) + "].clone()\n";
}

// The network input's x (or y) index at every pixel.
std::string index_map(bool x) {
  return std::string(
             "def forward(self, image1, image2):\n"
             "    xs = torch.arange(0, image1.size(") +
         (x ? "3" : "2") +
         "), device=image1.device).float()\n"
         "    return torch.zeros_like(image1[:, 0:1]) + xs" +
         (x ? "" : ".reshape(-1, 1)") + "\n";
}

class StereoModels : public ::testing::Test {
 protected:
  std::string save(const std::string& source, const std::string& meta,
                   const std::function<void(torch::jit::Module&)>& setup = {}) {
    torch::jit::Module module("Stereo" + std::to_string(counter_));
    if (setup) setup(module);
    module.define(source);
    torch::jit::ExtraFilesMap extra;
    if (!meta.empty()) extra["diastereo.json"] = meta;
    const std::string path = (dir_ / ("m" + std::to_string(counter_++) + ".pt")).string();
    module.save(path, extra);
    return path;
  }

  test::ScratchDir dir_;
  int counter_ = 0;
};

// A gradient in [3, 203] on three different bands (so min–max is not the identity), NaN-free.
PlanarImage texture(int w, int h, int c = 3, int seed = 0) {
  PlanarImage p{w, h, c, {}};
  for (int k = 0; k < c; ++k)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        p.data.push_back(3.f + float((x * 7 + y * (3 + seed) + k * 40) % 201));
  return p;
}

float pixel(const StereoResult& r, int x, int y) {
  return r.disparity[static_cast<std::size_t>(y) * r.width + x];
}

TEST_F(StereoModels, ConstantDisparityEverywhereIncludingTileSeams) {
  const StereoModel model(save(constant(37.25), metadata(k64)), {"cpu"});
  RunOptions options;
  options.tiles.overlap = 16;
  const StereoResult r = model.run(texture(150, 100), texture(150, 100), options);
  EXPECT_EQ(r.tiles.size(), 6u);  // 3 × 2 tiles of 64 with ≥ 16 px overlap
  ASSERT_EQ(r.disparity.size(), 150u * 100u);
  for (const float d : r.disparity) ASSERT_EQ(d, 37.25f);
  EXPECT_EQ(r.calls, 6);
}

// The echo of each channel equals the whole-image preparation, at every pixel, through tiles
// (per-tile statistics or a shifted padding offset would break it) and in a single window.
TEST_F(StereoModels, EchoReturnsTheWholeImagePreparationInChannelOrder) {
  const PlanarImage left = texture(150, 100), right = texture(150, 100, 3, 2);
  StereoMetadata m;
  m.channels = 3;
  const PlanarImage pl = prepare_image(left, m, {}), pr = prepare_image(right, m, {});
  RunOptions options;
  options.tiles.overlap = 16;
  for (const int channel : {0, 2}) {
    for (const std::string& shapes : {k64, std::string(R"([{"width": 160, "height": 128}])")}) {
      const StereoModel from_left(save(echo("image1", channel), metadata(shapes)), {"cpu"});
      const StereoModel from_right(save(echo("image2", channel), metadata(shapes)), {"cpu"});
      const StereoResult a = from_left.run(left, right, options);
      const StereoResult b = from_right.run(left, right, options);
      for (int y = 0; y < 100; ++y)
        for (int x = 0; x < 150; ++x) {
          ASSERT_EQ(pixel(a, x, y), pl.at(channel, x, y)) << x << "," << y << " " << shapes;
          ASSERT_EQ(pixel(b, x, y), pr.at(channel, x, y)) << x << "," << y;
        }
    }
  }
  // The stretch really happened: the left minimum 3 maps onto 0.
  EXPECT_EQ(pl.at(0, 0, 0), 0.f);
  // A panchromatic pair reaches channel 2 as a copy of its band.
  const PlanarImage pan = texture(150, 100, 1);
  const StereoModel third(save(echo("image2", 2), metadata(k64)), {"cpu"});
  const PlanarImage pp = prepare_image(pan, m, {});
  const StereoResult c = third.run(pan, pan, options);
  for (int i = 0; i < 150 * 100; ++i) ASSERT_EQ(c.disparity[i], pp.data[i]) << i;
}

// 50×40 in a 64×64 input: 7 px left and 12 px on top (InputPadder "sintel"), removed after.
TEST_F(StereoModels, UnpadsTheCentredPadding) {
  const StereoModel xs(save(index_map(true), metadata(k64)), {"cpu"});
  const StereoModel ys(save(index_map(false), metadata(k64)), {"cpu"});
  const StereoResult a = xs.run(texture(50, 40), texture(50, 40));
  const StereoResult b = ys.run(texture(50, 40), texture(50, 40));
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 50; ++x) {
      ASSERT_EQ(pixel(a, x, y), float(x + 7));
      ASSERT_EQ(pixel(b, x, y), float(y + 12));
    }
  // A dynamic export pads to the next multiple of 32: the same 64×64 here.
  const StereoModel dynamic(save(index_map(true), metadata("")), {"cpu"});
  EXPECT_EQ(pixel(dynamic.run(texture(50, 40), texture(50, 40)), 0, 0), 7.f);
}

// Reading 3 px to the right reaches the padding there, which repeats the last column.
TEST_F(StereoModels, PaddingReplicatesTheEdge) {
  const std::string shifted =
      "def forward(self, image1, image2):\n"
      "    return torch.roll(image1[:, 0:1], -3, 3)\n";
  const StereoModel model(save(shifted, metadata(k64)), {"cpu"});
  const PlanarImage left = texture(50, 40);
  StereoMetadata m;
  const PlanarImage p = prepare_image(left, m, {});
  const StereoResult r = model.run(left, left);
  for (int y = 0; y < 40; ++y) {
    EXPECT_EQ(pixel(r, 40, y), p.at(0, 43, y));
    for (int x = 47; x < 50; ++x) ASSERT_EQ(pixel(r, x, y), p.at(0, 49, y)) << x;
  }
}

TEST_F(StereoModels, SmallestFittingShapeIsChosen) {
  // Given largest first: the runner sorts by area.
  const std::string shapes =
      R"([{"width": 128, "height": 96, "method": "big"}, {"width": 64, "height": 64, "method": "small"}])";
  const StereoModel model(save(constant(2, "big") + constant(1, "small"), metadata(shapes)),
                          {"cpu"});
  EXPECT_EQ(model.run(texture(60, 50), texture(60, 50)).disparity[0], 1.f);
  EXPECT_EQ(model.run(texture(100, 80), texture(100, 80)).disparity[0], 2.f);
  EXPECT_EQ(model.run(texture(64, 70), texture(64, 70)).disparity[0], 2.f);
  // Larger than both: tiles of the largest; a tile asked for must be an exported shape.
  RunOptions options;
  options.tiles.overlap = 32;
  const StereoResult tiled = model.run(texture(300, 90), texture(300, 90), options);
  EXPECT_EQ(tiled.tiles.size(), 3u);
  for (const float d : tiled.disparity) ASSERT_EQ(d, 2.f);
  options.tiles.tile = InputShape{64, 64, ""};
  const StereoResult small = model.run(texture(300, 90), texture(300, 90), options);
  EXPECT_EQ(small.tiles.size(), 18u);  // (1 + ⌈236/32⌉) × (1 + ⌈26/32⌉)
  options.tiles.tile = InputShape{96, 96, ""};
  const NetError e =
      net_error_from([&] { model.run(texture(300, 90), texture(300, 90), options); });
  EXPECT_EQ(e.kind(), NetErrorKind::Usage);
  EXPECT_TRUE(mentions(e, "128x96")) << e.what();
}

// A trace frozen at 64×64 (like MonSter's resized positional embedding) whose metadata claims
// 96×96 fails loudly, naming the input shape.
TEST_F(StereoModels, FixedShapeModelGivenTheWrongSizeFailsClearly) {
  const std::string fixed =
      "def forward(self, image1, image2):\n"
      "    return image1[:, 0:1] * 0.0 + self.embedding\n";
  const std::string path =
      save(fixed, metadata(R"([{"width": 96, "height": 96}])"), [](torch::jit::Module& m) {
        m.register_buffer("embedding", torch::zeros({1, 1, 64, 64}));
      });
  const StereoModel model(path, {"cpu"});
  const NetError e = net_error_from([&] { model.run(texture(90, 90), texture(90, 90)); });
  EXPECT_EQ(e.kind(), NetErrorKind::Runtime);
  EXPECT_TRUE(mentions(e, "1x3x96x96")) << e.what();
  EXPECT_TRUE(mentions(e, "must match")) << e.what();
}

TEST_F(StereoModels, BatchIsTheExportsAndOnlyThat) {
  const std::string one = save(constant(5), metadata(k64));
  ModelRequest request{"cpu"};
  request.batch = 2;
  const NetError e = net_error_from([&] { StereoModel m(one, request); });
  EXPECT_EQ(e.kind(), NetErrorKind::Usage);
  EXPECT_TRUE(mentions(e, "batch 1")) << e.what();

  // A batch-2 export gets two tiles per call (the last call completed by a repeat); each tile
  // gets its own answer back: here the x index, so the seams show any mix-up.
  const std::string two = save(index_map(true), metadata(k64, R"(, "batch": 2)"));
  RunOptions options;
  options.tiles.overlap = 0;
  const StereoResult r = StereoModel(two, {"cpu"}).run(texture(192, 64), texture(192, 64), options);
  EXPECT_EQ(r.tiles.size(), 3u);
  EXPECT_EQ(r.calls, 2);
  for (int x = 0; x < 192; ++x) ASSERT_EQ(pixel(r, x, 10), float(x % 64)) << x;
  // An output whose batch differs from the input's is refused.
  const std::string first_only =
      "def forward(self, image1, image2):\n"
      "    return torch.zeros_like(image1[0:1, 0:1])\n";
  const StereoModel wrong(save(first_only, metadata(k64, R"(, "batch": 2)")), {"cpu"});
  const NetError b = net_error_from([&] { wrong.run(texture(64, 64), texture(64, 64)); });
  EXPECT_EQ(b.kind(), NetErrorKind::Input);
  EXPECT_TRUE(mentions(b, "shape")) << b.what();
}

TEST_F(StereoModels, MetadataMismatchesAreInputErrors) {
  const auto refused = [&](const std::string& meta, const ModelRequest& request,
                           const std::string& says) {
    const std::string path = save(constant(1), meta);
    const NetError e = net_error_from([&] { StereoModel m(path, request); });
    EXPECT_EQ(e.kind(), NetErrorKind::Input) << meta;
    EXPECT_TRUE(mentions(e, says)) << e.what();
  };
  ModelRequest cpu{"cpu"};
  refused("", cpu, "diastereo.json");
  refused(R"({"version": 1, "architecture": "lightglue", "output": "matches"})", cpu, "output");
  refused(metadata(k64, R"(, "channels": 2)"), cpu, "channels");
  refused(metadata(R"([{"width": 50, "height": 64}])"), cpu, "multiples");
  refused(metadata(k64, R"(, "device": "cuda")"), cpu, "cuda");
  ModelRequest raft{"cpu"};
  raft.architecture = "raft-stereo";
  refused(metadata(k64), raft, "architecture");
  ModelRequest iterations{"cpu"};
  iterations.iterations = 22;
  refused(metadata(k64), iterations, "iterations");
  const NetError missing =
      net_error_from([&] { StereoModel m((dir_ / "absent.pt").string(), cpu); });
  EXPECT_EQ(missing.kind(), NetErrorKind::Input);
  const NetError method = net_error_from([&] {
    StereoModel m(
        save(constant(1, "forward"), metadata(R"([{"width": 64, "height": 64, "method": "f64"}])")),
        cpu);
  });
  EXPECT_TRUE(mentions(method, "f64")) << method.what();
}

TEST_F(StereoModels, CentreCropLeavesNanOutside) {
  const StereoModel model(save(constant(9), metadata(k64)), {"cpu"});
  RunOptions options;
  options.centre_crop = 64;
  const StereoResult r = model.run(texture(100, 80), texture(100, 80), options);
  EXPECT_EQ(r.crop.x, 18);
  EXPECT_EQ(r.crop.y, 8);
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 100; ++x) {
      const bool inside = x >= 18 && x < 82 && y >= 8 && y < 72;
      if (inside)
        ASSERT_EQ(pixel(r, x, y), 9.f);
      else
        ASSERT_TRUE(std::isnan(pixel(r, x, y)));
    }
  EXPECT_EQ(r.tiles.size(), 1u);
}

TEST_F(StereoModels, PrecisionOnTheCpu) {
  const std::string path = save(constant(37), metadata(k64));
  ModelRequest fp16{"cpu"};
  fp16.precision = Precision::Fp16;
  EXPECT_EQ(net_error_from([&] { StereoModel m(path, fp16); }).kind(), NetErrorKind::Usage);
  ModelRequest bf16{"cpu"};
  bf16.precision = Precision::Bf16;
  const StereoModel model(path, bf16);
  EXPECT_EQ(model.run(texture(64, 64), texture(64, 64)).disparity[100], 37.f);
  EXPECT_EQ(net_error_from([&] { parse_precision("fp8"); }).kind(), NetErrorKind::Usage);
}

TEST_F(StereoModels, DeviceRequests) {
  const std::string path = save(constant(1), metadata(k64, R"(, "device": "any")"));
  EXPECT_EQ(net_error_from([&] { StereoModel m(path, {"gpu"}); }).kind(), NetErrorKind::Usage);
  if (!torch::cuda::is_available()) {
    EXPECT_EQ(net_error_from([&] { StereoModel m(path, {"cuda:0"}); }).kind(),
              NetErrorKind::Resource);
    EXPECT_EQ(StereoModel(path, {"auto"}).device(), "cpu");
  }
}

TEST_F(StereoModels, AotInductorPackagesNeedANewLibTorch) {
  if (stereo_aoti_available()) GTEST_SKIP() << "this build loads AOTInductor packages";
  const std::string package = (dir_ / "monster.pt2").string();
  test::write_text(package, "not a package");
  test::write_text((dir_ / "monster.json").string(), metadata(k64));
  const NetError e = net_error_from([&] { StereoModel m(package, {"cpu"}); });
  EXPECT_EQ(e.kind(), NetErrorKind::Input);
  EXPECT_TRUE(mentions(e, "2.6")) << e.what();
}

}  // namespace
}  // namespace diastereo::stereo_net
