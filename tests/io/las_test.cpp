// LAS 1.4 point clouds: round trip through our reader at 1 mm, the header and VLR bytes the spec
// fixes (read here byte by byte, not through our reader), the offset and bounds, streaming in
// bounded memory, nothing left behind by a failed write, and a clear Error for malformed files.
// tests/e2e/las_test.cpp reads our files with an independent reader (copc.js).

#include "diastereo/io/las.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>

#include "diastereo/core/error.hpp"
#include "support/test_support.hpp"

namespace diastereo::io {
namespace {
namespace fs = std::filesystem;
using test::error_from;
using test::ScratchDir;
using test::contains;


const std::vector<LasExtraDimension> kExtras = {
    {"epipolar_error", LasExtraType::Float32, "epipolar error (px)"},
    {"pair_index", LasExtraType::UInt16, "pair index (plan.json)"}};

LasLayout utm31_layout() {
  LasLayout layout;
  layout.epsg = 32631;
  layout.extras = kExtras;
  return layout;
}

// Points `first` to `first + n`, spread over kilometres in x and y, sub-millimetre fractions.
LasPoints example_points(std::size_t first, std::size_t n) {
  LasPoints p;
  p.extras.resize(2);
  for (std::size_t k = first; k < first + n; ++k) {
    const double i = static_cast<double>(k);
    p.xyz.insert(p.xyz.end(), {652345.12345 + 1.37 * i, 4891234.98765 - 0.91 * i,
                               -12.3456 + std::sqrt(2.0) * i});
    p.intensity.push_back(static_cast<std::uint16_t>(k * 37 % 4096));
    p.rgb.insert(p.rgb.end(), {static_cast<std::uint16_t>(257 * (k % 256)), 7 * 257, 65535});
    p.point_source.push_back(static_cast<std::uint16_t>(k % 3));
    p.extras[0].push_back(static_cast<float>(0.001 * i + 1.0 / 3.0));
    p.extras[1].push_back(static_cast<double>(k % 3));
  }
  return p;
}

std::string file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

template <class T>
T at(const std::string& bytes, std::size_t offset) {
  T value;
  std::memcpy(&value, bytes.data() + offset, sizeof(T));  // the test machines are little-endian
  return value;
}

void write_points(const fs::path& path, const std::vector<LasPoints>& chunks) {
  LasWriter writer(path, utm31_layout());
  for (const LasPoints& chunk : chunks) writer.write(chunk);
  writer.close();
}

TEST(Las, RoundTripKeepsEveryPointToTheMillimetre) {
  ScratchDir dir;
  const LasPoints all = example_points(0, 2500);
  write_points(dir / "cloud.las",
               {example_points(0, 1000), example_points(1000, 0), example_points(1000, 1500)});
  EXPECT_FALSE(fs::exists(dir.path() / ("cloud.las.tmp-" + std::to_string(getpid()))));

  LasReader reader(dir / "cloud.las");
  EXPECT_EQ(reader.count(), 2500u);
  EXPECT_EQ(reader.point_format(), 7);
  EXPECT_EQ(reader.epsg(), 32631);
  EXPECT_TRUE(contains(reader.wkt(), "UTM zone 31N")) << reader.wkt();
  ASSERT_EQ(reader.extras().size(), 2u);
  EXPECT_EQ(reader.extras()[0].name, "epipolar_error");
  EXPECT_EQ(reader.extras()[0].type, LasExtraType::Float32);
  EXPECT_EQ(reader.extras()[0].description, "epipolar error (px)");
  EXPECT_EQ(reader.extras()[1].name, "pair_index");
  EXPECT_EQ(reader.extras()[1].type, LasExtraType::UInt16);

  const LasPoints back = read_las(dir / "cloud.las");
  ASSERT_EQ(back.size(), all.size());
  double worst = 0;
  for (std::size_t i = 0; i < all.xyz.size(); ++i)
    worst = std::max(worst, std::abs(back.xyz[i] - all.xyz[i]));
  EXPECT_LE(worst, 0.0005 + 1e-9);
  EXPECT_GT(worst, 1e-5);  // the stored values are whole millimetres, not the doubles
  EXPECT_EQ(back.intensity, all.intensity);
  EXPECT_EQ(back.rgb, all.rgb);
  EXPECT_EQ(back.point_source, all.point_source);
  EXPECT_EQ(back.extras, all.extras);  // float32 and uint16 hold these values exactly
}

TEST(Las, HeaderAndVlrsAreTheSpecsBytes) {
  ScratchDir dir;
  write_points(dir / "cloud.las", {example_points(0, 10)});
  const std::string b = file_bytes(dir / "cloud.las");
  ASSERT_GE(b.size(), 375u);
  EXPECT_EQ(b.substr(0, 4), "LASF");
  EXPECT_EQ(at<std::uint16_t>(b, 6), 16);  // global encoding: WKT bit
  EXPECT_EQ(b[24], 1);
  EXPECT_EQ(b[25], 4);
  EXPECT_EQ(at<std::uint16_t>(b, 90), 0);  // creation day: unknown (same bytes every day)
  EXPECT_EQ(at<std::uint16_t>(b, 94), 375);
  EXPECT_EQ(at<std::uint32_t>(b, 100), 2u);  // WKT and Extra Bytes VLRs
  EXPECT_EQ(b[104], 7);
  EXPECT_EQ(at<std::uint16_t>(b, 105), 36 + 4 + 2);
  EXPECT_EQ(at<std::uint32_t>(b, 107), 0u);  // legacy count unused with format 7
  for (int c = 0; c < 3; ++c) EXPECT_EQ(at<double>(b, 131 + 8 * c), 0.001);
  EXPECT_EQ(at<double>(b, 155), 652000.0);   // first chunk's minimum, whole km down
  EXPECT_EQ(at<double>(b, 163), 4891000.0);  // min y is the last point's
  EXPECT_EQ(at<double>(b, 171), 0.0);
  EXPECT_EQ(at<std::uint64_t>(b, 247), 10u);
  EXPECT_EQ(at<std::uint64_t>(b, 255), 10u);  // all return 1
  for (int r = 1; r < 15; ++r) EXPECT_EQ(at<std::uint64_t>(b, 255 + 8 * r), 0u);

  // VLR 1: LASF_Projection / 2112, a NUL-terminated WKT.
  EXPECT_EQ(std::string(b.data() + 375 + 2), "LASF_Projection");
  EXPECT_EQ(at<std::uint16_t>(b, 375 + 18), 2112);
  const std::uint16_t wkt_length = at<std::uint16_t>(b, 375 + 20);
  const std::string wkt(b.data() + 375 + 54, wkt_length);
  EXPECT_EQ(wkt.back(), '\0');
  EXPECT_TRUE(contains(wkt, "AUTHORITY[\"EPSG\",\"32631\"]")) << wkt;
  EXPECT_EQ(epsg_of_wkt(wkt.c_str()), 32631);
  // VLR 2: LASF_Spec / 4, two 192-byte descriptors.
  const std::size_t eb = 375 + 54 + wkt_length;
  EXPECT_EQ(std::string(b.data() + eb + 2), "LASF_Spec");
  EXPECT_EQ(at<std::uint16_t>(b, eb + 18), 4);
  EXPECT_EQ(at<std::uint16_t>(b, eb + 20), 2 * 192);
  EXPECT_EQ(b[eb + 54 + 2], 9);  // float
  EXPECT_EQ(std::string(b.data() + eb + 54 + 4), "epipolar_error");
  EXPECT_EQ(std::string(b.data() + eb + 54 + 160), "epipolar error (px)");
  EXPECT_EQ(b[eb + 54 + 192 + 2], 3);  // unsigned short
  EXPECT_EQ(std::string(b.data() + eb + 54 + 192 + 4), "pair_index");
  const std::size_t data = at<std::uint32_t>(b, 96);
  EXPECT_EQ(data, eb + 54 + 2 * 192);
  EXPECT_EQ(b.size(), data + 10 * 42);

  // The first record: integers at 1 mm from the offset, return 1 of 1, class 0, colour, extras.
  const char* r = b.data() + data;
  EXPECT_EQ(at<std::int32_t>(b, data), 345123);  // 652345.12345 - 652000 at 1 mm
  EXPECT_EQ(at<std::int32_t>(b, data + 4), 234988);
  EXPECT_EQ(at<std::int32_t>(b, data + 8), -12346);
  EXPECT_EQ(r[14], 0x11);
  EXPECT_EQ(r[16], 0);
  EXPECT_EQ(at<std::uint16_t>(b, data + 34), 65535);  // blue
  EXPECT_EQ(at<float>(b, data + 36), 1.0f / 3.0f);
  EXPECT_EQ(at<std::uint16_t>(b, data + 40), 0);
}

TEST(Las, BoundsAreThoseOfTheStoredPoints) {
  ScratchDir dir;
  write_points(dir / "cloud.las", {example_points(0, 300), example_points(300, 200)});
  LasReader reader(dir / "cloud.las");
  const LasPoints back = read_las(dir / "cloud.las");
  for (int c = 0; c < 3; ++c) {
    double lo = INFINITY, hi = -INFINITY;
    for (std::size_t i = 0; i < back.size(); ++i)
      lo = std::min(lo, back.xyz[3 * i + c]), hi = std::max(hi, back.xyz[3 * i + c]);
    EXPECT_EQ(reader.min()[c], lo) << c;
    EXPECT_EQ(reader.max()[c], hi) << c;
  }
  EXPECT_NEAR(reader.max()[0], 652345.12345 + 1.37 * 499, 0.0005);
  EXPECT_NEAR(reader.min()[1], 4891234.98765 - 0.91 * 499, 0.0005);
}

TEST(Las, SameInputsGiveTheSameBytes) {
  ScratchDir dir;
  write_points(dir / "a.las", {example_points(0, 100)});
  write_points(dir / "b.las", {example_points(0, 100)});
  EXPECT_EQ(file_bytes(dir / "a.las"), file_bytes(dir / "b.las"));
}

TEST(Las, GivenOffsetIsKept) {
  ScratchDir dir;
  LasLayout layout = utm31_layout();
  layout.offset = {650000, 4890000, 100};
  {
    LasWriter writer(dir / "cloud.las", layout);
    writer.write(example_points(0, 5));
    writer.close();
  }
  LasReader reader(dir / "cloud.las");
  EXPECT_EQ(reader.offset()[0], 650000);
  EXPECT_EQ(reader.offset()[2], 100);
  EXPECT_NEAR(read_las(dir / "cloud.las").xyz[2], -12.3456, 0.0005);
}

TEST(Las, EmptyCloudIsAValidFile) {
  ScratchDir dir;
  write_points(dir / "empty.las", {});
  LasReader reader(dir / "empty.las");
  EXPECT_EQ(reader.count(), 0u);
  EXPECT_EQ(reader.epsg(), 32631);
  LasPoints chunk;
  EXPECT_EQ(reader.read(chunk, 100), 0u);
}

// Millions of points through the writer: its only point storage is the one chunk's records.
TEST(Las, StreamsInMemoryBoundedByTheChunk) {
  ScratchDir dir;
  constexpr std::size_t kChunk = 50000, kChunks = 40;  // 2 million points, 84 MB
  LasWriter writer(dir / "big.las", utm31_layout());
  const LasPoints chunk = example_points(0, kChunk);
  std::size_t largest = 0;
  for (std::size_t k = 0; k < kChunks; ++k) {
    writer.write(chunk);
    largest = std::max(largest, writer.buffer_bytes());
  }
  writer.close();
  EXPECT_EQ(writer.count(), kChunk * kChunks);
  EXPECT_LE(largest, kChunk * 42);
  LasReader reader(dir / "big.las");
  EXPECT_EQ(reader.count(), kChunk * kChunks);
  EXPECT_EQ(fs::file_size(dir / "big.las"),
            reader.count() * 42 + 375 + 54 + reader.wkt().size() + 1 + 54 + 2 * 192);
}

TEST(Las, FailedWriteLeavesNothing) {
  ScratchDir dir;
  {
    LasWriter writer(dir / "cloud.las", utm31_layout());
    writer.write(example_points(0, 10));
    // No close(): an exception on the way destroys the writer.
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
  LasPoints bad = example_points(0, 3);
  bad.xyz[4] = NAN;
  {
    LasWriter writer(dir / "cloud.las", utm31_layout());
    const Error e = error_from([&] { writer.write(bad); });
    EXPECT_EQ(e.kind(), ErrorKind::Usage);
    EXPECT_TRUE(contains(e.what(), "cloud.las")) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(Las, RefusesWhatItCannotWrite) {
  ScratchDir dir;
  Error e = error_from([&] { LasWriter(dir / "no" / "such" / "x.las", utm31_layout()); });
  EXPECT_EQ(e.kind(), ErrorKind::Usage);
  EXPECT_TRUE(contains(e.what(), "does not exist")) << e.what();
  LasLayout unknown = utm31_layout();
  unknown.epsg = 999999;
  e = error_from([&] { LasWriter(dir / "x.las", unknown); });
  EXPECT_EQ(e.kind(), ErrorKind::Usage);
  EXPECT_TRUE(contains(e.what(), "999999")) << e.what();
  LasLayout twice = utm31_layout();
  twice.extras.push_back(twice.extras[0]);
  e = error_from([&] { LasWriter(dir / "x.las", twice); });
  EXPECT_TRUE(contains(e.what(), "declared twice")) << e.what();
  EXPECT_TRUE(fs::is_empty(dir.path()));

  LasWriter writer(dir / "x.las", utm31_layout());
  LasPoints far = example_points(0, 2);
  far.xyz[3] = far.xyz[0] + 3e6;  // beyond ±2147 km from the first chunk's offset
  e = error_from([&] { writer.write(far); });
  EXPECT_TRUE(contains(e.what(), "2147 km")) << e.what();
  LasPoints short_rgb = example_points(0, 2);
  short_rgb.rgb.pop_back();
  e = error_from([&] { writer.write(short_rgb); });
  EXPECT_TRUE(contains(e.what(), "rgb has 5 values")) << e.what();
}

// A copy of a good file with `edit` applied to its bytes.
fs::path damaged(const ScratchDir& dir, const std::string& name,
                 const std::function<void(std::string&)>& edit) {
  if (!fs::exists(dir / "good.las")) write_points(dir / "good.las", {example_points(0, 20)});
  std::string bytes = file_bytes(dir / "good.las");
  edit(bytes);
  std::ofstream(dir / name, std::ios::binary) << bytes;
  return dir / name;
}

void expect_input_error(const fs::path& path, const std::string& part) {
  const Error e = error_from([&] { read_las(path); });
  EXPECT_EQ(e.kind(), ErrorKind::Input) << e.what();
  EXPECT_TRUE(contains(e.what(), path.filename().string())) << e.what();
  EXPECT_TRUE(contains(e.what(), part)) << e.what();
}

TEST(Las, RefusesMalformedFiles) {
  ScratchDir dir;
  expect_input_error(damaged(dir, "sig.las", [](std::string& b) { b[0] = 'X'; }), "\"LASF\"");
  expect_input_error(damaged(dir, "short.las", [](std::string& b) { b.resize(b.size() - 10); }),
                     "truncated");
  expect_input_error(damaged(dir, "header.las", [](std::string& b) { b.resize(300); }),
                     "truncated LAS 1.4 header");
  expect_input_error(damaged(dir, "pdrf.las", [](std::string& b) { b[104] = 11; }),
                     "format 11 is not supported (expected 0 to 10)");
  expect_input_error(damaged(dir, "laz.las", [](std::string& b) { b[104] = char(0x87); }), "LAZ");
  expect_input_error(damaged(dir, "version.las", [](std::string& b) { b[25] = 5; }), "version 1.5");
  expect_input_error(damaged(dir, "record.las", [](std::string& b) { b[105] = 20, b[106] = 0; }),
                     "shorter than format 7");
  expect_input_error(damaged(dir, "vlr.las", [](std::string& b) { b[395] = b[396] = char(0xff); }),
                     "runs past the point data");
  expect_input_error(dir / "missing.las", "cannot open");
  // Our own file, whole, still reads: the damage above is what was refused.
  EXPECT_EQ(read_las(dir / "good.las").size(), 20u);
}

TEST(Las, FormatNames) {
  EXPECT_EQ(cloud_format_names().parse("las"), CloudFormat::Las);
  EXPECT_EQ(cloud_format_names().name(CloudFormat::Ply), "ply");
  EXPECT_EQ(extension_of(CloudFormat::Las), ".las");
  EXPECT_EQ(cloud_format_names().choices(), "ply or las");
}

}  // namespace
}  // namespace diastereo::io
