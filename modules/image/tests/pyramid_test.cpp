#include "aeroptam/image/pyramid.hpp"

#include <gtest/gtest.h>

#include "synthetic.hpp"

namespace aeroptam::image {
namespace {

TEST(Pyramid, LevelSizesForVga) {
  const cv::Mat im = testing::random_image(640, 480, 1);
  const Result<ImagePyramid> p = ImagePyramid::build(im);
  ASSERT_TRUE(p.ok()) << p.error().message;
  ASSERT_EQ(p->num_levels(), 4);
  EXPECT_EQ(p->size(0), cv::Size(640, 480));
  EXPECT_EQ(p->size(1), cv::Size(320, 240));
  EXPECT_EQ(p->size(2), cv::Size(160, 120));
  EXPECT_EQ(p->size(3), cv::Size(80, 60));
  for (int l = 0; l < 4; ++l) {
    EXPECT_EQ(p->level(l).type(), CV_8UC1);
    EXPECT_TRUE(p->level(l).isContinuous());
  }
  EXPECT_EQ(level_scale(0), 1);
  EXPECT_EQ(level_scale(3), 8);
}

TEST(Pyramid, OddSizesDropLastColumnAndRow) {
  const cv::Mat im = testing::random_image(203, 157, 2);
  PyramidConfig cfg;
  cfg.num_levels = 3;
  const Result<ImagePyramid> p = ImagePyramid::build(im, cfg);
  ASSERT_TRUE(p.ok()) << p.error().message;
  ASSERT_EQ(p->num_levels(), 3);
  EXPECT_EQ(p->size(1), cv::Size(101, 78));
  EXPECT_EQ(p->size(2), cv::Size(50, 39));
}

TEST(Pyramid, HalfSampleIsRoundedBoxAverage) {
  const cv::Mat im = testing::random_image(256, 192, 3);
  const ImagePyramid p = ImagePyramid::build(im).value();
  for (int l = 1; l < p.num_levels(); ++l) {
    const cv::Mat& lo = p.level(l - 1);
    const cv::Mat& hi = p.level(l);
    for (int y = 0; y < hi.rows; ++y) {
      for (int x = 0; x < hi.cols; ++x) {
        const int s = lo.at<std::uint8_t>(2 * y, 2 * x) + lo.at<std::uint8_t>(2 * y, 2 * x + 1) +
                      lo.at<std::uint8_t>(2 * y + 1, 2 * x) + lo.at<std::uint8_t>(2 * y + 1, 2 * x + 1);
        ASSERT_EQ(hi.at<std::uint8_t>(y, x), (s + 2) / 4) << "level " << l << " at " << x << "," << y;
      }
    }
  }
  // Level 0 is a copy, not a view of the caller's buffer.
  EXPECT_NE(p.level(0).data, im.data);
  EXPECT_EQ(cv::norm(p.level(0), im, cv::NORM_INF), 0.0);
}

TEST(Pyramid, KnownHalfSampleValues) {
  cv::Mat im = (cv::Mat_<std::uint8_t>(2, 4) << 0, 1, 10, 20, 1, 1, 30, 41);
  cv::Mat out;
  half_sample(im, out);
  ASSERT_EQ(out.size(), cv::Size(2, 1));
  EXPECT_EQ(out.at<std::uint8_t>(0, 0), 1);   // (3 + 2) / 4 = 1.25 -> 1
  EXPECT_EQ(out.at<std::uint8_t>(0, 1), 25);  // 101 / 4 = 25.25 -> 25
}

TEST(Pyramid, AssignReusesBuffers) {
  ImagePyramid p;
  ASSERT_TRUE(p.assign(testing::random_image(320, 240, 4)).ok());
  const std::uint8_t* l2 = p.level(2).data;
  ASSERT_TRUE(p.assign(testing::random_image(320, 240, 5)).ok());
  EXPECT_EQ(p.level(2).data, l2);
}

TEST(Pyramid, RejectsBadInput) {
  const Result<ImagePyramid> colour = ImagePyramid::build(cv::Mat(480, 640, CV_8UC3, cv::Scalar::all(0)));
  ASSERT_FALSE(colour.ok());
  EXPECT_NE(colour.error().message.find("CV_8UC1"), std::string::npos);
  EXPECT_FALSE(ImagePyramid::build(cv::Mat()).ok());
  const Result<ImagePyramid> tiny = ImagePyramid::build(testing::random_image(100, 100, 6));  // level 3 = 12 px
  ASSERT_FALSE(tiny.ok());
  EXPECT_NE(tiny.error().message.find("level 3"), std::string::npos);
  PyramidConfig bad;
  bad.num_levels = 7;
  const Result<ImagePyramid> r = ImagePyramid::build(testing::random_image(640, 480, 7), bad);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("pyramid.num_levels"), std::string::npos);
}

TEST(Pyramid, CoordinateMapping) {
  // Level-L pixel i covers level-0 pixels i*2^L .. (i+1)*2^L - 1; its centre is their mean.
  EXPECT_DOUBLE_EQ(level_to_zero(Vec2(0, 0), 1).x(), 0.5);
  EXPECT_DOUBLE_EQ(level_to_zero(Vec2(0, 0), 3).x(), 3.5);
  EXPECT_DOUBLE_EQ(level_to_zero(Vec2(2, 5), 2).y(), 21.5);  // pixels 20..23
  EXPECT_DOUBLE_EQ(zero_to_level(Vec2(-0.5, -0.5), 3).x(), -0.5);  // image edges map to edges
  EXPECT_DOUBLE_EQ(zero_to_level(Vec2(639.5, 0), 3).x(), 79.5);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-10.0, 700.0);
  for (int i = 0; i < 100; ++i) {
    const Vec2 p(u(rng), u(rng));
    for (int l = 0; l < kMaxLevels; ++l) {
      EXPECT_NEAR((level_to_zero(zero_to_level(p, l), l) - p).norm(), 0.0, 1e-9);
      EXPECT_NEAR((zero_to_level(level_to_zero(p, l), l) - p).norm(), 0.0, 1e-9);
    }
    // Going up two levels at once equals going up one level twice.
    EXPECT_NEAR((zero_to_level(p, 2) - zero_to_level(Vec2(zero_to_level(p, 1)), 1)).norm(), 0.0, 1e-9);
  }
}

TEST(Pyramid, MappingIsConsistentWithHalfSampling) {
  // A linear ramp survives box averaging exactly, so level-L values at pixel centres equal the
  // ramp evaluated at the mapped level-0 position.
  // ramp value = x (0..255); each level's rounding adds at most 0.5 in total because the exact
  // averages are k + 0.5 at worst on level 1 and integers + 0.5 on later levels.
  const cv::Mat ramp = testing::render(256, 128, [](double x, double) { return x; });
  const ImagePyramid p = ImagePyramid::build(ramp).value();
  for (int l = 1; l < 4; ++l) {
    for (int x = 0; x < p.size(l).width; ++x) {
      const double x0 = level_to_zero(Vec2(x, 0), l).x();  // exact mean of the covered pixels
      EXPECT_NEAR(p.level(l).at<std::uint8_t>(2, x), x0, 0.5 + 1e-9) << "level " << l << " x " << x;
    }
  }
}

}  // namespace
}  // namespace aeroptam::image
