// read_npy_image: the arrays of the MonSter training layout read back, in every dtype and order
// NumPy writes, and every malformed file refused as an input error naming it.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

#include "diastereo/core/error.hpp"
#include "diastereo/eval/eval_disparity.hpp"
#include "diastereo/eval/npy.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "support/test_support.hpp"

namespace diastereo::eval {
namespace {

using test::error_from;
using test::ScratchDir;

bool contains(const char* text, const char* part) {
  return std::string(text).find(part) != std::string::npos;
}

// An NPY v1 file with this header dict and raw data bytes.
std::string npy(const std::string& dict, const std::string& data, char major = 1) {
  std::string header = dict + "\n";
  std::string out = std::string("\x93NUMPY", 6) + major + '\0';
  if (major == 1) {
    out += static_cast<char>(header.size() & 0xff);
    out += static_cast<char>(header.size() >> 8);
  } else {
    for (int i = 0; i < 4; ++i) out += static_cast<char>((header.size() >> (8 * i)) & 0xff);
  }
  return out + header + data;
}

template <class T>
std::string raw(std::initializer_list<T> values) {
  std::string out(values.size() * sizeof(T), '\0');
  std::memcpy(out.data(), std::data(values), out.size());
  return out;
}

TEST(ReadNpy, WhatWriteNpyImageWroteComesBackBitForBit) {
  ScratchDir dir;
  ImageF image(5, 3, 3);
  for (int b = 0; b < 3; ++b)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 5; ++x) image(x, y, b) = 100.f * b + 10.f * y + x + 0.25f;
  image(2, 1, 1) = NAN;
  write_npy_image(dir / "a.npy", image);
  const ImageF back = read_npy_image(dir / "a.npy");
  ASSERT_EQ(back.width(), 5);
  ASSERT_EQ(back.height(), 3);
  ASSERT_EQ(back.bands(), 3);
  for (int b = 0; b < 3; ++b)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 5; ++x)
        if (x == 2 && y == 1 && b == 1)
          EXPECT_TRUE(std::isnan(back(x, y, b)));
        else
          EXPECT_EQ(back(x, y, b), image(x, y, b)) << x << " " << y << " " << b;
}

// (H, W) = (2, 3): C order runs along rows, Fortran order down columns.
TEST(ReadNpy, FortranOrderAndIntegerTypesAndVersion2) {
  ScratchDir dir;
  io::write_file_atomically(dir / "f.npy",
                            npy("{'descr': '<i2', 'fortran_order': True, 'shape': (2, 3), }",
                                raw<std::int16_t>({0, 3, 1, 4, 2, -5})));
  const ImageF f = read_npy_image(dir / "f.npy");
  ASSERT_EQ(f.width(), 3);
  ASSERT_EQ(f.height(), 2);
  EXPECT_EQ(f(1, 0), 1.f);  // element [0, 1]
  EXPECT_EQ(f(0, 1), 3.f);  // element [1, 0]
  EXPECT_EQ(f(2, 1), -5.f);
  io::write_file_atomically(dir / "u.npy",
                            npy("{'descr': '|u1', 'fortran_order': False, 'shape': (1, 2, 2), }",
                                std::string("\x01\x02\x03\xff", 4), 2));
  const ImageF u = read_npy_image(dir / "u.npy");
  ASSERT_EQ(u.bands(), 2);
  EXPECT_EQ(u(1, 0, 0), 3.f);
  EXPECT_EQ(u(1, 0, 1), 255.f);
  io::write_file_atomically(
      dir / "d.npy",
      npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1, 1), }", raw<double>({-1.5})));
  EXPECT_EQ(read_npy_image(dir / "d.npy")(0, 0), -1.5f);
}

TEST(ReadNpy, MalformedFilesAreInputErrorsNamingTheFile) {
  ScratchDir dir;
  const std::string f4 = raw<float>({1, 2, 3, 4});
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"not NPY", "P6\n2 2\n255\n"},
      {"truncated data", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", f4)},
      {"big-endian", npy("{'descr': '>f4', 'fortran_order': False, 'shape': (2, 2), }", f4)},
      {"complex", npy("{'descr': '<c8', 'fortran_order': False, 'shape': (1, 2), }", f4)},
      {"4-D", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (1, 1, 2, 2), }", f4)},
      {"1-D", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (4,), }", f4)},
      {"empty", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (0, 4), }", "")},
      {"no shape", npy("{'descr': '<f4', 'fortran_order': False, }", f4)},
      {"bad shape", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, x), }", f4)},
      {"unterminated", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2", f4)},
      {"order", npy("{'descr': '<f4', 'fortran_order': 0, 'shape': (2, 2), }", f4)},
      {"version 9", npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2), }", f4, 9)},
      {"header past the end", std::string("\x93NUMPY\x01\x00\xff\x00{'descr'", 17)},
  };
  for (const auto& [name, bytes] : cases) {
    io::write_file_atomically(dir / "bad.npy", bytes);
    const Error e = error_from([&] { read_npy_image(dir / "bad.npy"); });
    EXPECT_EQ(e.kind(), ErrorKind::Input) << name << ": " << e.what();
    EXPECT_TRUE(contains(e.what(), "bad.npy")) << name << ": " << e.what();
  }
  // A shape far beyond the data: a resource refusal before any allocation, or the data check.
  io::write_file_atomically(
      dir / "huge.npy",
      npy("{'descr': '<f4', 'fortran_order': False, 'shape': (100000000, 100000000), }", f4));
  EXPECT_EQ(error_from([&] { read_npy_image(dir / "huge.npy"); }).kind(), ErrorKind::Resource);
}

TEST(ReadNpy, EvalDisparityReadsTheTrainingLayoutsDisparity) {
  ScratchDir dir;
  ImageF d(4, 2, 1, 7.5f);
  d(3, 1) = NAN;
  write_npy_image(dir / "left-right.iio", d);
  const ImageF gt = read_disparity_gt(dir / "left-right.iio");
  EXPECT_EQ(gt(0, 0), 7.5f);
  EXPECT_TRUE(std::isnan(gt(3, 1)));
  write_npy_image(dir / "rgb.npy", ImageF(4, 2, 3));
  EXPECT_TRUE(
      contains(error_from([&] { read_disparity_gt(dir / "rgb.npy"); }).what(), "1 channel"));
}

}  // namespace
}  // namespace diastereo::eval
