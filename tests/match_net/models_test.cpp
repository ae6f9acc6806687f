// The keypoint and matcher runners against tiny TorchScript models written here, whose outputs
// are known exactly: a "grid" detector that puts a keypoint on every STEP-th pixel of the
// network input and describes it by the input values there (plus the input's height, width and
// sum), so the preprocessing can be read back; and matchers doing mutual nearest neighbours or
// echoing their inputs. docs/learned-matching.md gives the contract they follow.
#include "diastereo/match_net/models.hpp"

#include <gtest/gtest.h>
#include <torch/cuda.h>
#include <torch/script.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "diastereo/net/error.hpp"
#include "support/net_errors.hpp"
#include "support/test_support.hpp"

namespace diastereo::match_net {
namespace {

using net::NetError;
using net::NetErrorKind;

namespace fs = std::filesystem;
using test::ScratchDir;

using diastereo::test::mentions;
using diastereo::test::net_error_from;

// diastereo.json as key -> raw JSON value, so a test can change or drop one field.
using Fields = std::map<std::string, std::string>;

std::string to_json(const Fields& fields) {
  std::string text = "{";
  for (const auto& [key, value] : fields) {
    text += (text.size() > 1 ? ", \"" : "\"") + key + "\": " + value;
  }
  return text + "}";
}

Fields keypoint_fields() {
  return {{"version", "1"},
          {"architecture", "\"disk\""},
          {"output", "\"keypoints\""},
          {"long_side", "0"},
          {"channels", "3"},
          {"value_range", "[0, 1]"}};
}

Fields matcher_fields() {
  return {{"version", "1"}, {"architecture", "\"lightglue\""}, {"output", "\"matches\""}};
}

// Keypoints on every `step`-th pixel centre of the input (raster order), plus `offset`;
// descriptor = [input channels there..., input height, input width, input sum]; score = channel 0.
std::string grid_body(int step, double offset) {
  return "    h = image.size(2)\n"
         "    w = image.size(3)\n"
         "    ys = torch.arange(0, h, " +
         std::to_string(step) +
         ", device=image.device)\n"
         "    xs = torch.arange(0, w, " +
         std::to_string(step) +
         ", device=image.device)\n"
         "    grid = torch.meshgrid([ys, xs], indexing='ij')\n"
         "    gy = grid[0].reshape(-1)\n"
         "    gx = grid[1].reshape(-1)\n"
         "    values = image[0][:, gy, gx].t()\n"
         "    n = gx.size(0)\n"
         "    shape = torch.tensor([float(h), float(w)], device=image.device)\n"
         "    extra = torch.cat([shape, image.sum().reshape(1)]).expand([n, 3])\n"
         "    desc = torch.cat([values, extra], 1)\n"
         "    kpts = torch.stack([gx, gy], 1).float() + " +
         std::to_string(offset) + "\n";
}

std::string grid_source(int step = 1, double offset = 0) {
  return "def forward(self, image):\n" + grid_body(step, offset) +
         "    return kpts, values[:, 0].clone(), desc\n";
}

const char* kMutualSource = R"(
def forward(self, kpts0, desc0, kpts1, desc1, size0, size1):
    d = torch.cdist(desc0[0], desc1[0], 2.0, 2)  # 2: exact differences, never a matmul
    nn01 = torch.argmin(d, 1)
    nn10 = torch.argmin(d, 0)
    idx0 = torch.arange(0, d.size(0), device=d.device)
    mutual = nn10[nn01] == idx0
    i0 = idx0[mutual]
    i1 = nn01[mutual]
    return torch.stack([i0, i1], 1), torch.exp(-d[i0, i1])
)";

// Matches (i, i) for i < 6 with scores [w0, h0, w1, h1, x of kpts0[1], y of kpts1[2]].
const char* kEchoSource = R"(
def forward(self, kpts0, desc0, kpts1, desc1, size0, size1):
    idx = torch.arange(0, 6, device=kpts0.device)
    scores = torch.cat([size0[0], size1[0], kpts0[0, 1, 0:1], kpts1[0, 2, 1:2]])
    return torch.stack([idx, idx], 1), scores
)";

class NetModels : public ::testing::Test {
 protected:
  // Saves a module of TorchScript `source`, with `metadata` as its diastereo.json unless empty.
  std::string save(const std::string& name, const std::string& source,
                   const std::string& metadata) {
    torch::jit::Module module("Test_" + name);
    module.define(source);
    torch::jit::ExtraFilesMap extra;
    if (!metadata.empty()) extra["diastereo.json"] = metadata;
    const std::string path = (dir_ / (name + ".pt")).string();
    module.save(path, extra);
    return path;
  }

  std::string grid_model(const Fields& fields, int step = 1, double offset = 0) {
    return save("grid" + std::to_string(counter_++), grid_source(step, offset), to_json(fields));
  }

  ScratchDir dir_;
  int counter_ = 0;
};

ImageBuffer make_image(int w, int h, int c, const std::function<float(int, int, int)>& value) {
  ImageBuffer image{w, h, c, std::vector<float>(static_cast<std::size_t>(w) * h * c), {0.f, 1.f}};
  for (int k = 0; k < c; ++k) {
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x)
        image.data[(static_cast<std::size_t>(k) * h + y) * w + x] = value(x, y, k);
    }
  }
  return image;
}

ImageBuffer constant_image(int w, int h, int c, float v) {
  return make_image(w, h, c, [v](int, int, int) { return v; });
}

float desc(const Keypoints& k, std::size_t i, int j) {
  return k.descriptors[i * k.dim + j];
}

// ---------------------------------------------------------------------------------------------
// Reading model files.

TEST_F(NetModels, ReadsMetadataFromTheArchive) {
  Fields fields = keypoint_fields();
  fields["stride"] = "16";
  fields["max_keypoints"] = "2048";
  fields["device"] = "\"cpu\"";
  const ModelMetadata m = read_metadata(grid_model(fields));
  EXPECT_EQ(m.architecture, "disk");
  EXPECT_EQ(m.stride, 16);
  EXPECT_EQ(m.max_keypoints, 2048);
  EXPECT_EQ(m.device, "cpu");
}

TEST_F(NetModels, ArchiveWithoutMetadataIsRefused) {
  const std::string path = save("bare", grid_source(), "");
  const NetError error = net_error_from([&] { KeypointModel model(path, "cpu"); });
  EXPECT_EQ(error.kind(), NetErrorKind::Input);
  EXPECT_TRUE(mentions(error, "diastereo.json")) << error.what();
}

TEST_F(NetModels, MissingFileIsAnInputError) {
  const NetError error =
      net_error_from([&] { KeypointModel model((dir_ / "absent.pt").string(), "cpu"); });
  EXPECT_EQ(error.kind(), NetErrorKind::Input);
  EXPECT_TRUE(mentions(error, "not found")) << error.what();
}

TEST_F(NetModels, CorruptFilesAreInputErrors) {
  const std::string garbage = (dir_ / "garbage.pt").string();
  test::write_text(garbage, "this is not a zip archive");
  EXPECT_EQ(net_error_from([&] { KeypointModel model(garbage, "cpu"); }).kind(),
            NetErrorKind::Input);
  const std::string whole = test::read_text(grid_model(keypoint_fields()));
  const std::string truncated = (dir_ / "truncated.pt").string();
  test::write_text(truncated, whole.substr(0, whole.size() / 2));
  EXPECT_EQ(net_error_from([&] { KeypointModel model(truncated, "cpu"); }).kind(),
            NetErrorKind::Input);
}

TEST_F(NetModels, PackagesNeedTheirSidecarAndANewLibTorch) {
  if (aoti_available()) GTEST_SKIP() << "this build loads AOTInductor packages";
  const std::string package = (dir_ / "disk.pt2").string();
  test::write_text(package, "not really a package");
  EXPECT_TRUE(mentions(net_error_from([&] { KeypointModel model(package, "cpu"); }), "disk.json"));
  test::write_text(dir_ / "disk.json", to_json(keypoint_fields()));
  const NetError error = net_error_from([&] { KeypointModel model(package, "cpu"); });
  EXPECT_EQ(error.kind(), NetErrorKind::Input);
  EXPECT_TRUE(mentions(error, "2.6")) << error.what();
}

// ---------------------------------------------------------------------------------------------
// Devices.

TEST_F(NetModels, DeviceStringsAreChecked) {
  const std::string path = grid_model(keypoint_fields());
  for (const char* bad : {"gpu", "cuda:", "cuda:x", "cuda:-1", "CPU"}) {
    EXPECT_EQ(net_error_from([&] { KeypointModel model(path, bad); }).kind(), NetErrorKind::Usage)
        << bad;
  }
  EXPECT_EQ(KeypointModel(path, "cpu").device(), "cpu");
  if (!torch::cuda::is_available()) {
    EXPECT_EQ(KeypointModel(path, "auto").device(), "cpu");
    EXPECT_EQ(net_error_from([&] { KeypointModel model(path, "cuda"); }).kind(),
              NetErrorKind::Resource);
    EXPECT_EQ(net_error_from([&] { KeypointModel model(path, "cuda:1"); }).kind(),
              NetErrorKind::Resource);
  }
}

TEST_F(NetModels, TracedDeviceMustMatch) {
  Fields fields = keypoint_fields();
  fields["device"] = "\"cuda\"";
  const std::string path = grid_model(fields);
  const NetError error = net_error_from([&] { KeypointModel model(path, "cpu"); });
  EXPECT_EQ(error.kind(), NetErrorKind::Input);
  EXPECT_TRUE(mentions(error, "exported for cuda")) << error.what();
  if (!torch::cuda::is_available()) {
    EXPECT_EQ(net_error_from([&] { KeypointModel model(path, "auto"); }).kind(),
              NetErrorKind::Resource);
  }
  fields["device"] = "\"cpu\"";
  EXPECT_EQ(KeypointModel(grid_model(fields), "auto").device(), "cpu");
}

// ---------------------------------------------------------------------------------------------
// Which model is which.

TEST_F(NetModels, RefusesTheWrongArchitectureAndRole) {
  Fields fields = keypoint_fields();
  fields["architecture"] = "\"superpoint\"";
  const std::string superpoint = grid_model(fields);
  const NetError error = net_error_from([&] {
    KeypointModel model(superpoint, "cpu", {-1, "disk"});
  });
  EXPECT_EQ(error.kind(), NetErrorKind::Input);
  EXPECT_TRUE(mentions(error, "superpoint")) << error.what();
  EXPECT_NO_THROW(KeypointModel(superpoint, "cpu"));  // no architecture asked for

  const std::string matcher = save("mutual", kMutualSource, to_json(matcher_fields()));
  EXPECT_EQ(net_error_from([&] { KeypointModel model(matcher, "cpu"); }).kind(),
            NetErrorKind::Input);
  EXPECT_EQ(net_error_from([&] { MatcherModel model(superpoint, "cpu"); }).kind(),
            NetErrorKind::Input);
  EXPECT_EQ(net_error_from([&] { MatcherModel model(matcher, "cpu", {"superglue"}); }).kind(),
            NetErrorKind::Input);
}

TEST_F(NetModels, RefusesImagesWithTheWrongChannels) {
  const KeypointModel rgb(grid_model(keypoint_fields()), "cpu");
  const NetError error = net_error_from([&] { rgb.run(constant_image(4, 4, 2, 0.5f)); });
  EXPECT_EQ(error.kind(), NetErrorKind::Input);
  EXPECT_TRUE(mentions(error, "\"channels\"")) << error.what();

  Fields fields = keypoint_fields();
  fields["channels"] = "1";
  const KeypointModel grey(grid_model(fields), "cpu");
  EXPECT_EQ(net_error_from([&] { grey.run(constant_image(4, 4, 3, 0.5f)); }).kind(),
            NetErrorKind::Input);
}

TEST_F(NetModels, MalformedBuffersAreUsageErrors) {
  const KeypointModel model(grid_model(keypoint_fields()), "cpu");
  ImageBuffer image = constant_image(4, 4, 3, 0.5f);
  image.data.pop_back();
  EXPECT_EQ(net_error_from([&] { model.run(image); }).kind(), NetErrorKind::Usage);
  const std::vector<float> mask(15, 1.f);
  EXPECT_EQ(net_error_from([&] { model.run(constant_image(4, 4, 3, 0.5f), mask); }).kind(),
            NetErrorKind::Usage);
}

// ---------------------------------------------------------------------------------------------
// Preprocessing and keypoint geometry, read back through the grid model.

TEST_F(NetModels, KeypointsComeBackWithThePixelCentreRule) {
  Fields fields = keypoint_fields();
  fields["long_side"] = "16";
  const KeypointModel model(grid_model(fields), "cpu");
  const Keypoints k = model.run(constant_image(30, 20, 3, 0.5f));  // resized to 16x10
  ASSERT_EQ(k.size(), 160u);
  ASSERT_EQ(k.dim, 6);
  EXPECT_EQ(k.image_size, (std::array<int, 2>{30, 20}));
  for (std::size_t n = 0; n < k.size(); ++n) {
    const int i = static_cast<int>(n % 16), j = static_cast<int>(n / 16);
    EXPECT_FLOAT_EQ(k.xy[2 * n], static_cast<float>((i + 0.5) * 30.0 / 16.0 - 0.5));
    EXPECT_FLOAT_EQ(k.xy[2 * n + 1], static_cast<float>((j + 0.5) * 2.0 - 0.5));
    EXPECT_EQ(desc(k, n, 3), 10.f);  // network input height
    EXPECT_EQ(desc(k, n, 4), 16.f);  // and width
  }
}

TEST_F(NetModels, SubpixelKeypointsUseTheSameRule) {
  Fields fields = keypoint_fields();
  fields["long_side"] = "10";
  const KeypointModel model(grid_model(fields, 2, 0.25), "cpu");
  const Keypoints k = model.run(constant_image(20, 30, 3, 0.5f));  // portrait: resized 6x10
  ASSERT_EQ(k.size(), 15u);
  EXPECT_EQ(desc(k, 0, 3), 10.f);
  EXPECT_EQ(desc(k, 0, 4), 6.f);
  // Input keypoint (2.25, 4.25) is the 8th of the 3-wide grid.
  EXPECT_FLOAT_EQ(k.xy[2 * 7], static_cast<float>(2.75 * 20.0 / 6.0 - 0.5));
  EXPECT_FLOAT_EQ(k.xy[2 * 7 + 1], static_cast<float>(4.75 * 3.0 - 0.5));
}

// A linear ramp survives a Gaussian blur and bilinear sampling unchanged away from the borders,
// so each descriptor must equal the ramp at the keypoint's full-image position: this checks the
// resize and the coordinate rule against each other.
void expect_ramp_at_keypoints(const Keypoints& k, int width, int height, double margin) {
  int checked = 0;
  for (std::size_t n = 0; n < k.size(); ++n) {
    const double x = k.xy[2 * n], y = k.xy[2 * n + 1];
    if (x < margin || y < margin || x > width - 1 - margin || y > height - 1 - margin) continue;
    EXPECT_NEAR(desc(k, n, 0), 2 * x + 3, 1e-4) << x;
    EXPECT_NEAR(desc(k, n, 1), 3 * y + 1, 1e-4) << y;
    EXPECT_NEAR(desc(k, n, 2), 7, 1e-5);
    ++checked;
  }
  EXPECT_GT(checked, 10);
}

TEST_F(NetModels, ResizeSamplesTheImageWhereTheKeypointsSay) {
  Fields fields = keypoint_fields();
  fields["long_side"] = "16";
  const KeypointModel model(grid_model(fields), "cpu");
  const auto ramp = [](int x, int y, int c) {
    return c == 0 ? 2.f * x + 3 : c == 1 ? 3.f * y + 1 : 7.f;
  };
  expect_ramp_at_keypoints(model.run(make_image(32, 16, 3, ramp)), 32, 16, 2.5);  // shrink by 2
  expect_ramp_at_keypoints(model.run(make_image(8, 4, 3, ramp)), 8, 4, 0.0);      // grow by 2
  expect_ramp_at_keypoints(model.run(make_image(48, 40, 3, ramp)), 48, 40, 4.5);  // 16x13
}

// kornia's antialiasing for a shrink by 2: sigma 0.5, kernel [a, 1, a] / (1 + 2a) with
// a = exp(-2), then bilinear sampling halfway between pixel pairs.
double blurred_impulse(int x, int y, int cx, int cy) {
  const double a = std::exp(-2.0);
  const auto k = [a](int d) {
    return d == 0 ? 1 / (1 + 2 * a) : std::abs(d) == 1 ? a / (1 + 2 * a) : 0;
  };
  return k(x - cx) * k(y - cy);
}

TEST_F(NetModels, GaussianAntialiasIsKorniasBeforeBilinear) {
  Fields fields = keypoint_fields();
  fields["long_side"] = "4";
  fields["channels"] = "1";
  const ImageBuffer impulse =
      make_image(8, 8, 1, [](int x, int y, int) { return x == 3 && y == 2 ? 1.f : 0.f; });
  const Keypoints k = KeypointModel(grid_model(fields), "cpu").run(impulse);
  ASSERT_EQ(k.size(), 16u);
  for (int j = 0; j < 4; ++j) {
    for (int i = 0; i < 4; ++i) {
      double expected = 0;
      for (int d = 0; d < 4; ++d)
        expected += 0.25 * blurred_impulse(2 * i + d % 2, 2 * j + d / 2, 3, 2);
      EXPECT_NEAR(desc(k, j * 4 + i, 0), expected, 1e-6) << i << "," << j;
    }
  }

  fields["antialias"] = "\"none\"";
  const Keypoints plain = KeypointModel(grid_model(fields), "cpu").run(impulse);
  for (std::size_t n = 0; n < plain.size(); ++n) EXPECT_EQ(desc(plain, n, 0), n == 5 ? 0.25f : 0.f);

  fields["antialias"] = "\"triangle\"";
  const KeypointModel triangle(grid_model(fields), "cpu");
  const Keypoints wide = triangle.run(impulse);
  EXPECT_GT(desc(wide, 6, 0), 0.f);  // its wider support reaches the impulse; bilinear's does not
  EXPECT_EQ(desc(plain, 6, 0), 0.f);
  const Keypoints flat = triangle.run(constant_image(8, 8, 1, 0.5f));
  for (std::size_t n = 0; n < flat.size(); ++n) EXPECT_FLOAT_EQ(desc(flat, n, 0), 0.5f);
}

TEST_F(NetModels, ValuesAreMappedOntoTheModelsRange) {
  Fields fields = keypoint_fields();
  fields["value_range"] = "[-1, 1]";
  ImageBuffer image = make_image(3, 1, 3, [](int x, int, int) {
    return x == 0 ? 0.f : x == 1 ? 51.f : 255.f;
  });
  image.range = {0.f, 255.f};
  const Keypoints k = KeypointModel(grid_model(fields), "cpu").run(image);
  ASSERT_EQ(k.size(), 3u);
  EXPECT_FLOAT_EQ(desc(k, 0, 0), -1.f);
  EXPECT_NEAR(desc(k, 1, 1), -0.6f, 1e-6);
  EXPECT_FLOAT_EQ(desc(k, 2, 2), 1.f);
}

TEST_F(NetModels, GreyImagesAreStackedToThreeChannels) {
  const KeypointModel model(grid_model(keypoint_fields()), "cpu");
  const Keypoints k =
      model.run(make_image(4, 3, 1, [](int x, int y, int) { return 0.1f * (x + 4 * y); }));
  ASSERT_EQ(k.dim, 6);
  for (std::size_t n = 0; n < k.size(); ++n) {
    EXPECT_EQ(desc(k, n, 0), desc(k, n, 1));
    EXPECT_EQ(desc(k, n, 0), desc(k, n, 2));
  }
}

TEST_F(NetModels, PaddingToTheStrideGivesNoKeypoints) {
  Fields fields = keypoint_fields();
  fields["stride"] = "8";
  const Keypoints k = KeypointModel(grid_model(fields), "cpu").run(constant_image(12, 5, 3, 1.f));
  ASSERT_EQ(k.size(), 60u);  // of the 16x8 input's 128
  for (std::size_t n = 0; n < k.size(); ++n) {
    EXPECT_LT(k.xy[2 * n], 12.f);
    EXPECT_LT(k.xy[2 * n + 1], 5.f);
  }
  EXPECT_EQ(desc(k, 0, 3), 8.f);
  EXPECT_EQ(desc(k, 0, 4), 16.f);
  EXPECT_EQ(desc(k, 0, 5), 180.f);  // zero padding: only the 12x5x3 ones count

  fields["padding"] = "\"replicate\"";
  const Keypoints r = KeypointModel(grid_model(fields), "cpu").run(constant_image(12, 5, 3, 1.f));
  EXPECT_EQ(desc(r, 0, 5), 384.f);  // 16x8x3
}

TEST_F(NetModels, FixedTileSizeIsPaddedToAndEnforced) {
  Fields fields = keypoint_fields();
  fields["tile_size"] = "[16, 16]";
  const KeypointModel model(grid_model(fields), "cpu");
  const Keypoints k = model.run(constant_image(12, 5, 3, 1.f));
  EXPECT_EQ(k.size(), 60u);
  EXPECT_EQ(desc(k, 0, 3), 16.f);
  EXPECT_EQ(net_error_from([&] { model.run(constant_image(20, 5, 3, 1.f)); }).kind(),
            NetErrorKind::Input);
}

TEST_F(NetModels, MaskIsAppliedAtFullResolution) {
  Fields fields = keypoint_fields();
  fields["long_side"] = "16";
  const KeypointModel model(grid_model(fields), "cpu");
  std::vector<float> mask(32 * 16, 1.f);
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 16; ++x) mask[y * 32 + x] = 0.f;
  }
  const Keypoints k = model.run(constant_image(32, 16, 3, 0.5f), mask);
  // Resized column i sits at full x = 2i + 0.5, in full pixel 2i + 1: columns 8..15 are kept.
  ASSERT_EQ(k.size(), 64u);
  for (std::size_t n = 0; n < k.size(); ++n) EXPECT_GE(k.xy[2 * n], 16.5f);
}

TEST_F(NetModels, MaxKeypointsKeepsTheStrongestDeterministically) {
  Fields fields = keypoint_fields();
  fields["channels"] = "1";
  fields["max_keypoints"] = "3";
  const std::string path = grid_model(fields);
  const std::vector<float> values{5, 1, 5, 3, 2, 5, 0, 4};  // 4x2, score = value
  const ImageBuffer image =
      make_image(4, 2, 1, [&](int x, int y, int) { return values[y * 4 + x]; });
  const auto xs = [](const Keypoints& k) {
    std::vector<float> out;
    for (std::size_t n = 0; n < k.size(); ++n) out.push_back(k.xy[2 * n] + 4 * k.xy[2 * n + 1]);
    return out;
  };
  EXPECT_EQ(xs(KeypointModel(path, "cpu").run(image)), (std::vector<float>{0, 2, 5}));
  EXPECT_EQ(xs(KeypointModel(path, "cpu", {2, ""}).run(image)), (std::vector<float>{0, 2}));
  EXPECT_EQ(KeypointModel(path, "cpu", {0, ""}).run(image).size(), 8u);
}

TEST_F(NetModels, RunsAreRepeatable) {
  Fields fields = keypoint_fields();
  fields["long_side"] = "24";
  const KeypointModel model(grid_model(fields), "cpu");
  const ImageBuffer image = make_image(
      37, 29, 3, [](int x, int y, int c) { return std::sin(0.3f * x * (c + 1) + 0.7f * y); });
  const Keypoints first = model.run(image);
  for (int run = 0; run < 3; ++run) {
    const Keypoints again = model.run(image);
    EXPECT_EQ(again.xy, first.xy);
    EXPECT_EQ(again.descriptors, first.descriptors);
  }
}

TEST_F(NetModels, DictOutputsAreAccepted) {
  const std::string source = "def forward(self, image):\n" + grid_body(1, 0) +
                             "    return {'descriptors': desc, 'keypoints': kpts, "
                             "'scores': values[:, 0].clone()}\n";
  const Keypoints k = KeypointModel(save("dict", source, to_json(keypoint_fields())), "cpu")
                          .run(constant_image(3, 2, 3, 0.5f));
  EXPECT_EQ(k.size(), 6u);
  EXPECT_EQ(k.dim, 6);
}

TEST_F(NetModels, BrokenContractsAndFailuresAreReported) {
  const std::string two =
      save("two", "def forward(self, image):\n" + grid_body(1, 0) + "    return kpts, desc\n",
           to_json(keypoint_fields()));
  const NetError count =
      net_error_from([&] { KeypointModel(two, "cpu").run(constant_image(2, 2, 3, 0.f)); });
  EXPECT_EQ(count.kind(), NetErrorKind::Input);
  EXPECT_TRUE(mentions(count, "contract")) << count.what();

  Fields fields = keypoint_fields();
  fields["descriptor_dim"] = "128";
  const NetError dim = net_error_from(
      [&] { KeypointModel(grid_model(fields), "cpu").run(constant_image(2, 2, 3, 0.f)); });
  EXPECT_EQ(dim.kind(), NetErrorKind::Input);
  EXPECT_TRUE(mentions(dim, "descriptor")) << dim.what();

  const std::string failing = save("failing", R"(
def forward(self, image):
    bad = image.reshape([-1, 7])
    return bad, bad, bad
)",
                                   to_json(keypoint_fields()));
  const NetError runtime =
      net_error_from([&] { KeypointModel(failing, "cpu").run(constant_image(4, 4, 3, 0.f)); });
  EXPECT_EQ(runtime.kind(), NetErrorKind::Runtime);
  EXPECT_TRUE(mentions(runtime, "failing.pt")) << runtime.what();
}

// ---------------------------------------------------------------------------------------------
// Matchers.

Keypoints hand_keypoints(const std::vector<float>& descriptors,
                         std::array<int, 2> size = {100, 50}) {
  Keypoints k;
  k.dim = 1;
  k.image_size = size;
  k.descriptors = descriptors;
  for (std::size_t i = 0; i < descriptors.size(); ++i) {
    k.xy.push_back(static_cast<float>(i) + 0.5f);
    k.xy.push_back(static_cast<float>(2 * i) + 0.25f);
    k.scores.push_back(1.f);
  }
  return k;
}

TEST_F(NetModels, MatcherKeepsMutualMatchesAboveTheThreshold) {
  const MatcherModel matcher(save("mutual", kMutualSource, to_json(matcher_fields())), "cpu");
  const Keypoints a = hand_keypoints({0.f, 10.f, 20.f}), b = hand_keypoints({10.2f, 0.1f, 50.f});
  // Nearest neighbours: a0<->b1 and a1<->b0 are mutual; a2 -> b0 is not.
  const Matches all = matcher.match(a, b, 0.f);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all.pairs[0], (std::array<int, 2>{0, 1}));
  EXPECT_EQ(all.pairs[1], (std::array<int, 2>{1, 0}));
  EXPECT_NEAR(all.scores[0], std::exp(-0.1), 1e-6);
  EXPECT_NEAR(all.scores[1], std::exp(-0.2), 1e-5);
  const Matches strict = matcher.match(a, b, 0.85f);
  ASSERT_EQ(strict.size(), 1u);
  EXPECT_EQ(strict.pairs[0], (std::array<int, 2>{0, 1}));
  EXPECT_EQ(matcher.match(a, b).size(), 2u);  // LightGlue's default 0.1
}

TEST_F(NetModels, MatcherReceivesFullImageKeypointsAndSizes) {
  const MatcherModel echo(save("echo", kEchoSource, to_json(matcher_fields())), "cpu");
  const std::vector<float> six(6, 0.f);
  const Matches m =
      echo.match(hand_keypoints(six, {640, 480}), hand_keypoints(six, {300, 200}), 0.f);
  EXPECT_EQ(m.scores, (std::vector<float>{640, 480, 300, 200, 1.5f, 4.25f}));
}

TEST_F(NetModels, MatcherChecksThresholdsDimensionsAndIndices) {
  Fields fields = matcher_fields();
  fields["filter_threshold"] = "0.1";
  fields["descriptor_dim"] = "1";
  const MatcherModel matcher(save("mutual", kMutualSource, to_json(fields)), "cpu");
  const Keypoints a = hand_keypoints({0.f, 10.f});
  EXPECT_EQ(net_error_from([&] { matcher.match(a, a, 0.05f); }).kind(), NetErrorKind::Usage);
  EXPECT_EQ(matcher.match(a, a, 0.1f).size(), 2u);

  Keypoints wide = a;
  wide.dim = 2;
  wide.descriptors = {0.f, 0.f, 1.f, 1.f};
  EXPECT_EQ(net_error_from([&] { matcher.match(a, wide, 0.1f); }).kind(), NetErrorKind::Usage);
  EXPECT_EQ(net_error_from([&] { matcher.match(wide, wide, 0.1f); }).kind(), NetErrorKind::Input);
  Keypoints broken = a;
  broken.scores.pop_back();
  EXPECT_EQ(net_error_from([&] { matcher.match(broken, a, 0.1f); }).kind(), NetErrorKind::Usage);

  const std::string out_of_range = save("range", R"(
def forward(self, kpts0, desc0, kpts1, desc1, size0, size1):
    return torch.tensor([[5, 0]], device=kpts0.device), torch.ones([1], device=kpts0.device)
)",
                                        to_json(matcher_fields()));
  EXPECT_EQ(net_error_from([&] { MatcherModel(out_of_range, "cpu").match(a, a, 0.1f); }).kind(),
            NetErrorKind::Input);
}

TEST_F(NetModels, EmptySidesGiveNoMatchesWithoutRunningTheModel) {
  const MatcherModel failing(save("fails", R"(
def forward(self, kpts0, desc0, kpts1, desc1, size0, size1):
    bad = kpts0.reshape([-1, 7])
    return bad, bad
)",
                                  to_json(matcher_fields())),
                             "cpu");
  const Keypoints none = hand_keypoints({}), some = hand_keypoints({1.f, 2.f});
  EXPECT_EQ(failing.match(none, some, 0.1f).size(), 0u);
  EXPECT_EQ(failing.match(some, none, 0.1f).size(), 0u);
  EXPECT_EQ(net_error_from([&] { failing.match(some, some, 0.1f); }).kind(), NetErrorKind::Runtime);
}

TEST_F(NetModels, CombinedArchiveServesBothRoles) {
  const std::string source = "def extract(self, image):\n" + grid_body(1, 0) +
                             "    return kpts, values[:, 0].clone(), desc\n" +
                             std::string(kMutualSource).replace(1, 11, "def match");
  Fields fields = keypoint_fields();
  fields["architecture"] = "\"disk+lightglue\"";
  fields["output"] = "\"keypoints+matches\"";
  fields["long_side"] = "16";
  const std::string path = save("combined", source, to_json(fields));
  const KeypointModel disk(path, "cpu", {-1, "disk"});
  const MatcherModel lightglue(path, "cpu", {"lightglue"});
  EXPECT_EQ(net_error_from([&] {
              KeypointModel model(path, "cpu", {-1, "lightglue"});
            }).kind(),
            NetErrorKind::Input);

  const ImageBuffer image = make_image(24, 12, 3, [](int x, int y, int c) {
    return c == 0 ? x : c == 1 ? y : 0.f;
  });
  const Keypoints k = disk.run(image);
  ASSERT_EQ(k.size(), 16u * 8u);
  const Matches m = lightglue.match(k, k, 0.5f);
  ASSERT_EQ(m.size(), k.size());
  for (std::size_t n = 0; n < m.size(); ++n) {
    EXPECT_EQ(m.pairs[n], (std::array<int, 2>{static_cast<int>(n), static_cast<int>(n)}));
    EXPECT_FLOAT_EQ(m.scores[n], 1.f);
  }
}

}  // namespace
}  // namespace diastereo::match_net
