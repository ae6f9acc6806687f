// eval-disparity's metrics (docs/design/evaluation.md §8) and the NPY files of the training layout.

#include "diastereo/eval/eval_disparity.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "diastereo/eval/npy.hpp"
#include "diastereo/io/atomic_file.hpp"
#include "diastereo/io/file.hpp"
#include "diastereo/io/raster.hpp"
#include "support/test_support.hpp"

namespace diastereo::eval {
namespace {

using diastereo::test::ScratchDir;

TEST(DisparityMetrics, KnownErrorsAndMissingPredictions) {
  ImageF gt(4, 2, 1, 10.0f), pred(4, 2, 1, 10.0f);
  pred(0, 0) = 10.5f;  // |e| 0.5
  pred(1, 0) = 12.0f;  // 2
  pred(2, 0) = 6.0f;   // 4
  pred(3, 0) = NAN;    // missing on valid GT: not good, not in EPE
  gt(3, 1) = NAN;      // invalid GT: ignored
  const DisparityMetrics m = disparity_metrics(pred, gt);
  EXPECT_EQ(m.valid_gt, 7);
  EXPECT_EQ(m.compared, 6);
  EXPECT_DOUBLE_EQ(m.epe, 6.5 / 6);
  EXPECT_DOUBLE_EQ(m.rmse, std::sqrt((0.25 + 4 + 16) / 6));
  EXPECT_DOUBLE_EQ(m.good1, 4.0 / 7);
  EXPECT_DOUBLE_EQ(m.good3, 5.0 / 7);
  EXPECT_DOUBLE_EQ(m.good5, 6.0 / 7);
}

TEST(DisparityMetrics, SmallerPredictionIsComparedWithTheGtCentreCrop) {
  ImageF gt(7, 5, 1, 0.0f), pred(4, 2, 1, 1.0f);
  for (int y = 1; y < 3; ++y)
    for (int x = 1; x < 5; ++x) gt(x, y) = 1.0f;  // offsets (7−4)/2 = 1, (5−2)/2 = 1
  EXPECT_DOUBLE_EQ(disparity_metrics(pred, gt).epe, 0.0);
  EXPECT_EQ(diastereo::test::error_from([&] { disparity_metrics(gt, pred); }).kind(),
            ErrorKind::Input);
}

TEST(DisparityMetrics, PooledValuesAreWeightedByPixelsAndRmseKeepsTheQuirk) {
  DisparityMetrics a, b;
  a.valid_gt = a.compared = 100, a.epe = 1, a.rmse = 1, a.good1 = 1, a.good3 = 1, a.good5 = 1;
  b.valid_gt = b.compared = 300, b.epe = 3, b.rmse = 5, b.good1 = 0, b.good3 = 0.5, b.good5 = 1;
  const PooledDisparityMetrics p = pool({a, b});
  EXPECT_DOUBLE_EQ(p.epe, 2.5);
  EXPECT_DOUBLE_EQ(p.good1, 0.25);
  EXPECT_DOUBLE_EQ(p.good3, 0.625);
  EXPECT_DOUBLE_EQ(p.rmse_reference, 4.0);               // (100·1 + 300·5) / 400
  EXPECT_DOUBLE_EQ(p.rmse_pooled, std::sqrt(76.0 / 4));  // (100·1 + 300·25) / 400
}

TEST(DisparityMetrics, KittiPngIsDividedBy256WithZeroInvalid) {
  ScratchDir dir;
  cv::Mat png(2, 3, CV_16U, cv::Scalar(0));
  png.at<std::uint16_t>(0, 1) = 256 * 40 + 128;  // 40.5 px
  png.at<std::uint16_t>(1, 2) = 1;
  ASSERT_TRUE(cv::imwrite((dir / "gt.png").string(), png));
  const ImageF gt = read_disparity_gt(dir / "gt.png");
  EXPECT_TRUE(std::isnan(gt(0, 0)));
  EXPECT_FLOAT_EQ(gt(1, 0), 40.5f);
  EXPECT_FLOAT_EQ(gt(2, 1), 1.0f / 256);
  cv::Mat png8(2, 3, CV_8U, cv::Scalar(3));
  ASSERT_TRUE(cv::imwrite((dir / "g8.png").string(), png8));
  EXPECT_EQ(diastereo::test::error_from([&] { read_disparity_gt(dir / "g8.png"); }).kind(),
            ErrorKind::Input);
}

// A GT in another dataset's convention (US3D / DFC2019 Track 2 style: -999 where there is none,
// undeclared; the right pixel at u + d): read as it is, -999 is a disparity and every sign is
// wrong, which the metrics show; read with its nodata and negated, it scores our prediction
// exactly.
TEST(DisparityMetrics, GtOfAnotherConventionIsReadWithItsNodataAndSign) {
  ScratchDir dir;
  ImageF gt(3, 2, 1, -12.0f), pred(3, 2, 1, 12.0f);
  gt(1, 0) = -999.0f;
  io::WriteOptions undeclared;
  undeclared.nodata = 1e30;  // declared, but not -999
  io::write_raster(dir / "gt.tif", gt, undeclared);

  const ImageF as_is = read_disparity_gt(dir / "gt.tif");
  EXPECT_FLOAT_EQ(as_is(1, 0), -999.0f);
  EXPECT_EQ(disparity_metrics(pred, as_is).valid_gt, 6);
  EXPECT_NEAR(disparity_metrics(pred, as_is).epe, (5 * 24.0 + 1011) / 6, 1e-9);

  GtReading reading;
  reading.nodata = -999;
  reading.negate = true;
  const ImageF read = read_disparity_gt(dir / "gt.tif", reading);
  EXPECT_TRUE(std::isnan(read(1, 0)));
  EXPECT_FLOAT_EQ(read(0, 0), 12.0f);
  const DisparityMetrics m = disparity_metrics(pred, read);
  EXPECT_EQ(m.valid_gt, 5);
  EXPECT_DOUBLE_EQ(m.epe, 0.0);

  reading.nodata = NAN;
  EXPECT_EQ(diastereo::test::error_from([&] { read_disparity_gt(dir / "gt.tif", reading); }).kind(),
            ErrorKind::Usage);
}

TEST(Npy, HeaderIsVersion1AlignedTo64AndTheDataFollowsInCOrder) {
  const std::string b = npy_bytes_f32({1, 2, 3, 4, 5, 6}, {2, 3, 1});
  ASSERT_EQ(b.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  const std::size_t header = 10 + (unsigned char)b[8] + 256 * (unsigned char)b[9];
  EXPECT_EQ(header % 64, 0u);
  EXPECT_EQ(b[header - 1], '\n');
  const std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 1), }";
  EXPECT_EQ(b.substr(10, dict.size()), dict);
  ASSERT_EQ(b.size(), header + 24);
  float last;
  std::memcpy(&last, b.data() + header + 20, 4);
  EXPECT_EQ(last, 6.0f);
  EXPECT_NE(npy_bytes_f32({1}, {1}).find("'shape': (1,)"), std::string::npos);
}

TEST(Npy, ImagesArePixelInterleaved) {
  ScratchDir dir;
  ImageF img(2, 1, 3);
  for (int b = 0; b < 3; ++b)
    for (int x = 0; x < 2; ++x) img(x, 0, b) = static_cast<float>(10 * x + b);
  write_npy_image(dir / "i.iio", img);
  const std::string bytes = io::read_file(dir / "i.iio");
  const std::size_t header = 10 + (unsigned char)bytes[8] + 256 * (unsigned char)bytes[9];
  float v[6];
  std::memcpy(v, bytes.data() + header, sizeof v);
  EXPECT_EQ(std::vector<float>(v, v + 6), (std::vector<float>{0, 1, 2, 10, 11, 12}));
}

}  // namespace
}  // namespace diastereo::eval
