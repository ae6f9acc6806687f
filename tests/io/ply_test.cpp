// PLY point clouds: exact round trip of what we write, streaming by chunks, the header layout
// other tools rely on, files written by others (s2p's CRS comment, big-endian, ASCII, other
// elements), and a clear Error for every malformed file.

#include "diastereo/io/ply.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>

#include "diastereo/core/error.hpp"
#include "support/test_support.hpp"

namespace diastereo::io {
namespace {
namespace fs = std::filesystem;
using test::error_from;
using test::ScratchDir;
using test::contains;


PlyCloud example_cloud(std::size_t n) {
  PlyCloud cloud;
  cloud.epsg = 32740;
  cloud.comments = {"created by diastereo test"};
  cloud.extra_names = {"confidence", "residual"};
  cloud.extras.resize(2);
  for (std::size_t i = 0; i < n; ++i) {
    cloud.xyz.insert(cloud.xyz.end(), {355000.123456789 + 0.1 * i, 7650000.5 - 3.0 * i,
                                       -12.25 + std::sqrt(2.0) * i});
    cloud.rgb.insert(cloud.rgb.end(), {static_cast<std::uint8_t>(i), 7, 255});
    cloud.extras[0].push_back(0.5f * i);
    cloud.extras[1].push_back(-1e-3f * i);
  }
  return cloud;
}

void expect_same_points(const PlyCloud& a, const PlyCloud& b) {
  EXPECT_EQ(a.xyz, b.xyz);
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_EQ(a.extra_names, b.extra_names);
  EXPECT_EQ(a.extras, b.extras);
}

TEST(Ply, RoundTripIsExact) {
  ScratchDir dir;
  const PlyCloud cloud = example_cloud(1000);
  write_ply(dir / "cloud.ply", cloud);
  const PlyCloud back = read_ply(dir / "cloud.ply");
  EXPECT_EQ(back.epsg, 32740);
  EXPECT_EQ(back.comments, cloud.comments);
  EXPECT_EQ(back.size(), 1000u);
  expect_same_points(back, cloud);
  EXPECT_FALSE(fs::exists(dir.path() / ("cloud.ply.tmp-" + std::to_string(getpid()))));
}

TEST(Ply, HeaderIsTheDocumentedLayout) {
  ScratchDir dir;
  write_ply(dir / "cloud.ply", example_cloud(2));
  const std::string text = test::read_text(dir / "cloud.ply");
  const std::string expected =
      "ply\nformat binary_little_endian 1.0\ncomment crs EPSG:32740\n"
      "comment created by diastereo test\nelement vertex 2\n"
      "property double x\nproperty double y\nproperty double z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property float confidence\nproperty float residual\nend_header\n";
  ASSERT_EQ(text.substr(0, expected.size()), expected);
  EXPECT_EQ(text.size(), expected.size() + 2 * (24 + 3 + 8));
  double x0 = 0;  // little-endian on every host we build for
  std::memcpy(&x0, text.data() + expected.size(), 8);
  if (std::endian::native == std::endian::little) {
    EXPECT_EQ(x0, 355000.123456789);
  }
}

TEST(Ply, CloudWithoutColoursOrExtrasOrCrs) {
  ScratchDir dir;
  PlyCloud cloud;
  cloud.xyz = {1, 2, 3, 4, 5, 6};
  write_ply(dir / "plain.ply", cloud);
  PlyReader reader(dir / "plain.ply");
  EXPECT_EQ(reader.epsg(), 0);
  EXPECT_FALSE(reader.has_rgb());
  EXPECT_TRUE(reader.extra_names().empty());
  EXPECT_EQ(reader.count(), 2u);
  expect_same_points(read_ply(dir / "plain.ply"), cloud);
}

TEST(Ply, EmptyCloudIsValid) {
  ScratchDir dir;
  write_ply(dir / "empty.ply", PlyCloud{});
  PlyReader reader(dir / "empty.ply");
  EXPECT_EQ(reader.count(), 0u);
  PlyCloud chunk;
  EXPECT_EQ(reader.read(chunk, 10), 0u);
}

TEST(Ply, ReadsInChunksThatConcatenateToTheCloud) {
  ScratchDir dir;
  const PlyCloud cloud = example_cloud(10);
  write_ply(dir / "cloud.ply", cloud);
  PlyReader reader(dir / "cloud.ply");
  EXPECT_EQ(reader.count(), 10u);
  EXPECT_TRUE(reader.has_rgb());
  EXPECT_EQ(reader.extra_names(), cloud.extra_names);
  PlyCloud all, chunk;
  all.extras.resize(2);
  std::vector<std::size_t> sizes;
  while (const std::size_t n = reader.read(chunk, 4)) {
    sizes.push_back(n);
    EXPECT_EQ(chunk.size(), n);
    all.xyz.insert(all.xyz.end(), chunk.xyz.begin(), chunk.xyz.end());
    all.rgb.insert(all.rgb.end(), chunk.rgb.begin(), chunk.rgb.end());
    for (int k = 0; k < 2; ++k)
      all.extras[k].insert(all.extras[k].end(), chunk.extras[k].begin(), chunk.extras[k].end());
    all.extra_names = chunk.extra_names;
  }
  EXPECT_EQ(sizes, (std::vector<std::size_t>{4, 4, 2}));
  EXPECT_EQ(chunk.size(), 0u);
  expect_same_points(all, cloud);
}

TEST(Ply, ReadsS2pCrsCommentAndOtherFloatLayouts) {
  ScratchDir dir;
  // As s2p's plyfile writes it, but with float32 coordinates and an int extra.
  std::string text =
      "ply\r\nformat binary_little_endian 1.0\r\ncomment created by S2P\r\n"
      "comment projection: CRS epsg:32631\r\nelement vertex 2\r\nproperty float x\r\n"
      "property float y\r\nproperty float z\r\nproperty int label\r\nend_header\r\n";
  const float values[2][3] = {{1.5f, -2.25f, 100.f}, {3.f, 4.f, 5.f}};
  for (int i = 0; i < 2; ++i) {
    text.append(reinterpret_cast<const char*>(values[i]), 12);
    const std::int32_t label = -7 * i;
    text.append(reinterpret_cast<const char*>(&label), 4);
  }
  test::write_text(dir / "s2p.ply", text);
  const PlyCloud cloud = read_ply(dir / "s2p.ply");
  EXPECT_EQ(cloud.epsg, 32631);
  EXPECT_EQ(cloud.comments, std::vector<std::string>{"created by S2P"});
  EXPECT_EQ(cloud.xyz, (std::vector<double>{1.5, -2.25, 100, 3, 4, 5}));
  EXPECT_TRUE(cloud.rgb.empty());
  ASSERT_EQ(cloud.extra_names, std::vector<std::string>{"label"});
  EXPECT_EQ(cloud.extras[0], (std::vector<float>{0.f, -7.f}));
}

template <class T>
std::string big_endian(T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if (std::endian::native == std::endian::little)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  return std::string(bytes, sizeof(T));
}

TEST(Ply, ReadsBigEndianAndSkipsOtherElements) {
  ScratchDir dir;
  std::string text =
      "ply\nformat binary_big_endian 1.0\nelement camera 1\nproperty short id\n"
      "element vertex 1\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property double z\nproperty double y\nproperty double x\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  text += big_endian<std::int16_t>(3);
  text += std::string("\x0a\x14\x1e", 3);
  text += big_endian(30.5) + big_endian(20.25) + big_endian(-10.0);
  text += std::string("\x03", 1) + big_endian<std::int32_t>(0) + big_endian<std::int32_t>(0) +
          big_endian<std::int32_t>(0);
  test::write_text(dir / "be.ply", text);
  const PlyCloud cloud = read_ply(dir / "be.ply");
  EXPECT_EQ(cloud.xyz, (std::vector<double>{-10, 20.25, 30.5}));
  EXPECT_EQ(cloud.rgb, (std::vector<std::uint8_t>{10, 20, 30}));
  EXPECT_TRUE(cloud.extra_names.empty());
}

TEST(Ply, ReadsAscii) {
  ScratchDir dir;
  test::write_text(dir / "ascii.ply",
                   "ply\nformat ascii 1.0\ncomment crs EPSG:2154\nelement vertex 3\n"
                   "property double x\nproperty double y\nproperty double z\n"
                   "property float intensity\nend_header\n"
                   "1 2 3 0.5\n-4.5 5e3 6 1\n  7\t8 9.25 -2\n");
  PlyReader reader(dir / "ascii.ply");
  EXPECT_EQ(reader.epsg(), 2154);
  PlyCloud chunk;
  ASSERT_EQ(reader.read(chunk, 2), 2u);
  EXPECT_EQ(chunk.xyz, (std::vector<double>{1, 2, 3, -4.5, 5000, 6}));
  ASSERT_EQ(reader.read(chunk, 2), 1u);
  EXPECT_EQ(chunk.xyz, (std::vector<double>{7, 8, 9.25}));
  EXPECT_EQ(chunk.extras[0], std::vector<float>{-2.f});
  EXPECT_EQ(reader.read(chunk, 2), 0u);
}

Error read_error(const fs::path& path) {
  return error_from([&] { read_ply(path); });
}

TEST(Ply, TruncatedBinaryIsRefusedWhenOpened) {
  ScratchDir dir;
  write_ply(dir / "cloud.ply", example_cloud(100));
  const std::string text = test::read_text(dir / "cloud.ply");
  test::write_text(dir / "cut.ply", text.substr(0, text.size() - 1));
  const Error error = error_from([&] { PlyReader reader(dir / "cut.ply"); });
  EXPECT_EQ(error.kind(), ErrorKind::Input);
  EXPECT_TRUE(contains(error.what(), "cut.ply")) << error.what();
  EXPECT_TRUE(contains(error.what(), "truncated")) << error.what();

  test::write_text(dir / "header_only.ply", text.substr(0, text.find("property double y")));
  EXPECT_TRUE(contains(read_error(dir / "header_only.ply").what(), "end_header"));
}

TEST(Ply, TruncatedAsciiIsRefused) {
  ScratchDir dir;
  test::write_text(dir / "a.ply",
                   "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                   "property float z\nend_header\n1 2 3\n4 5\n");
  const Error error = read_error(dir / "a.ply");
  EXPECT_EQ(error.kind(), ErrorKind::Input);
  EXPECT_TRUE(contains(error.what(), "vertex 1")) << error.what();
}

TEST(Ply, MalformedHeadersAreRefusedClearly) {
  ScratchDir dir;
  const std::string xyz = "property double x\nproperty double y\nproperty double z\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"not a ply\n", "not a PLY file"},
      {"ply\nformat binary_middle_endian 1.0\nend_header\n", "binary_middle_endian"},
      {"ply\nformat ascii 2.0\nend_header\n", "version"},
      {"ply\nformat ascii 1.0\nelement vertex 0\nproperty double x\nproperty double y\n"
       "end_header\n",
       "no property z"},
      {"ply\nformat ascii 1.0\nelement point 0\n" + xyz + "end_header\n", "no \"vertex\""},
      {"ply\nformat ascii 1.0\nelement vertex 0\n" + xyz +
           "property list uchar int n\nend_header\n",
       "list"},
      {"ply\nformat ascii 1.0\nelement vertex 0\nproperty quad x\nend_header\n", "quad"},
      {"ply\nformat ascii 1.0\nelement vertex -3\n" + xyz + "end_header\n", "element vertex -3"},
      {"ply\nelement vertex 0\n" + xyz + "end_header\n", "no format"},
  };
  for (const auto& [header, message] : cases) {
    test::write_text(dir / "bad.ply", header);
    const Error error = read_error(dir / "bad.ply");
    EXPECT_EQ(error.kind(), ErrorKind::Input) << header;
    EXPECT_TRUE(contains(error.what(), message)) << header << " → " << error.what();
  }
  EXPECT_TRUE(contains(read_error(dir / "missing.ply").what(), "not found"));
}

TEST(Ply, HugeVertexCountIsTruncationNotOverflow) {
  ScratchDir dir;
  test::write_text(dir / "huge.ply",
                   "ply\nformat binary_little_endian 1.0\nelement vertex 9223372036854775807\n"
                   "property double x\nproperty double y\nproperty double z\nend_header\n");
  EXPECT_TRUE(contains(read_error(dir / "huge.ply").what(), "truncated"));
}

TEST(Ply, InconsistentCloudsAreUsageErrorsAndWriteNothing) {
  ScratchDir dir;
  auto write_error = [&](PlyCloud cloud) {
    return error_from([&] { write_ply(dir / "out.ply", cloud); });
  };
  PlyCloud cloud = example_cloud(3);
  cloud.xyz.pop_back();
  EXPECT_TRUE(contains(write_error(cloud).what(), "multiple of 3"));
  cloud = example_cloud(3);
  cloud.rgb.pop_back();
  EXPECT_TRUE(contains(write_error(cloud).what(), "rgb"));
  cloud = example_cloud(3);
  cloud.extras[1].pop_back();
  EXPECT_TRUE(contains(write_error(cloud).what(), "residual"));
  cloud = example_cloud(3);
  cloud.extra_names[1] = "z";
  EXPECT_TRUE(contains(write_error(cloud).what(), "reserved"));
  cloud = example_cloud(3);
  cloud.extra_names[1] = "two words";
  EXPECT_TRUE(contains(write_error(cloud).what(), "blanks"));
  cloud = example_cloud(3);
  cloud.comments.push_back("line\nbreak");
  EXPECT_EQ(write_error(cloud).kind(), ErrorKind::Usage);
  EXPECT_FALSE(fs::exists(dir / "out.ply"));
}

}  // namespace
}  // namespace diastereo::io
