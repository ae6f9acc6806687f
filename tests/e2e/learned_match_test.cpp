// lightglue-match --method disk-lightglue end to end, with a tiny combined model made here whose
// answer is known: keypoints on every interior pixel, descriptors = the 5 × 5 patch around it,
// matched by mutual nearest neighbours. On a texture shifted by an integer offset every match
// must carry exactly that offset, through the whole path (stretch, model I/O, chip origin,
// filters, match file).

#if defined(DIASTEREO_WITH_TORCH)

#include <gtest/gtest.h>
#include <torch/script.h>

#include <nlohmann/json.hpp>
#include <random>

#include "diastereo/io/raster.hpp"
#include "support/test_support.hpp"

namespace diastereo::test {
namespace {

const char* kPatchModel = R"(
def extract(self, image):
    h = image.size(2)
    w = image.size(3)
    ys = torch.arange(2, h - 2, device=image.device)
    xs = torch.arange(2, w - 2, device=image.device)
    grid = torch.meshgrid([ys, xs], indexing='ij')
    gy = grid[0].reshape(-1)
    gx = grid[1].reshape(-1)
    parts = []
    for dy in range(-2, 3):
        for dx in range(-2, 3):
            parts.append(image[0, 0, gy + dy, gx + dx])
    desc = torch.stack(parts, 1)
    kpts = torch.stack([gx, gy], 1).float()
    return kpts, desc[:, 12].clone(), desc

def match(self, kpts0, desc0, kpts1, desc1, size0, size1):
    d = torch.cdist(desc0[0], desc1[0], 2.0, 2)
    nn01 = torch.argmin(d, 1)
    nn10 = torch.argmin(d, 0)
    idx0 = torch.arange(0, d.size(0), device=d.device)
    mutual = nn10[nn01] == idx0
    i0 = idx0[mutual]
    i1 = nn01[mutual]
    return torch.stack([i0, i1], 1), torch.exp(-d[i0, i1])
)";

std::string save_model(const std::filesystem::path& path) {
  torch::jit::Module module("PatchMatcher");
  module.define(kPatchModel);
  torch::jit::ExtraFilesMap extra;
  extra["diastereo.json"] =
      R"({"version": 1, "architecture": "disk+lightglue", "output": "keypoints+matches",
                              "long_side": 0, "channels": 3, "value_range": [0, 1]})";
  module.save(path.string(), extra);
  return path.string();
}

TEST(LearnedMatchCli, TinyPatchModelRecoversAnIntegerShiftExactly) {
  ScratchDir dir;
  const std::string model = save_model(dir / "patch.pt");
  // A random 8-bit texture (so the stretch is the identity) and its copy moved by (+3, −2).
  std::mt19937 rng(3);
  ImageF left(48, 40), right(48, 40, 1, 0.0f);
  for (float& v : left.values()) v = static_cast<float>(rng() % 256);
  left(0, 0) = 0, left(1, 0) = 255;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 48; ++x) {
      const int sx = x - 3, sy = y + 2;
      right(x, y) = sx >= 0 && sy < 40 ? left(sx, sy) : left((x * 7) % 48, (y * 5) % 40);
    }
  right(0, 0) = 0, right(1, 0) = 255;  // same extremes: the same stretch on both sides
  io::write_raster(dir / "left.tif", left);
  io::write_raster(dir / "right.tif", right);
  const CommandResult r =
      run_tool("lightglue-match",
               "'" + (dir / "left.tif").string() + "' '" + (dir / "right.tif").string() + "' -o '" +
                   (dir / "m.json").string() + "' --method disk-lightglue --model '" + model +
                   "' --device cpu --ransac 0 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto matches = nlohmann::json::parse(read_text(dir / "m.json"))["matches"];
  ASSERT_GT(matches.size(), 1000u);
  int exact = 0;
  for (const auto& m : matches)
    exact += m[2].get<double>() - m[0].get<double>() == 3.0 &&
             m[3].get<double>() - m[1].get<double>() == -2.0;
  // Every keypoint whose patch is inside the shifted copy matches exactly; a few random ones
  // elsewhere may pair up by chance.
  EXPECT_GT(exact, 0.95 * matches.size());
}

TEST(LearnedMatchCli, MissingModelIsAnInputError) {
  ScratchDir dir;
  io::write_raster(dir / "a.tif", ImageF(32, 32, 1, 1.0f));
  const CommandResult r =
      run_tool("lightglue-match",
               "'" + (dir / "a.tif").string() + "' '" + (dir / "a.tif").string() + "' -o '" +
                   (dir / "m.json").string() + "' --method disk-lightglue --model /nonexistent.pt");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("/nonexistent.pt"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace diastereo::test

#endif
