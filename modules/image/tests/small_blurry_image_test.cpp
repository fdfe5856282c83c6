#include "aeroptam/image/small_blurry_image.hpp"

#include <gtest/gtest.h>

#include "synthetic.hpp"

namespace aeroptam::image {
namespace {

// Large-scale texture: structure at the thumbnail's scale (1 thumbnail pixel = 16 level-0 px).
const testing::SmoothTexture& texture() {
  static const testing::SmoothTexture t(31, 640, 480, 160, 25.0, 60.0, 90.0);
  return t;
}

SmallBlurryImage sbi_of(const cv::Mat& im) { return SmallBlurryImage::from_pyramid(ImagePyramid::build(im).value()); }

// Level-0 image seen through the thumbnail warp W_s(x) = R(angle)(x - c_s) + c_s + t_s, i.e.
// cur(W0(x0)) = f(x0) with W0 the same warp in level-0 pixels (centre c0, translation 16 t_s).
cv::Mat render_warped(double angle, const Vec2& t_s) {
  const Vec2 c0(319.5, 239.5);
  const Vec2 t0 = 16.0 * t_s;
  const double ca = std::cos(angle);
  const double sa = std::sin(angle);
  return testing::render(640, 480, [&](double x, double y) {
    // W0^-1(y) = R^-1 (y - c0 - t0) + c0
    const Vec2 d = Vec2(x, y) - c0 - t0;
    const Vec2 p(ca * d.x() + sa * d.y(), -sa * d.x() + ca * d.y());
    return texture()(p.x() + c0.x(), p.y() + c0.y());
  });
}

TEST(SmallBlurryImage, SizeAndZeroMean) {
  const SmallBlurryImage s = sbi_of(render_warped(0.0, Vec2::Zero()));
  EXPECT_EQ(s.size(), cv::Size(40, 30));
  EXPECT_EQ(s.image().type(), CV_32FC1);
  EXPECT_NEAR(cv::mean(s.image())[0], 0.0, 1e-4);
  double lo = 0;
  double hi = 0;
  cv::minMaxLoc(s.image(), &lo, &hi);
  EXPECT_GT(hi - lo, 20.0);  // the texture survives the blur
  // Fewer pyramid levels give the same thumbnail size.
  PyramidConfig two;
  two.num_levels = 2;
  const SmallBlurryImage s2 =
      SmallBlurryImage::from_pyramid(ImagePyramid::build(render_warped(0.0, Vec2::Zero()), two).value());
  EXPECT_EQ(s2.size(), cv::Size(40, 30));
  EXPECT_LT(s.zmssd(s2), 1.0);  // box averaging in one go or in steps: same up to rounding
}

TEST(SmallBlurryImage, ZmssdRanksSimilarity) {
  const SmallBlurryImage a = sbi_of(render_warped(0.0, Vec2::Zero()));
  const SmallBlurryImage near = sbi_of(render_warped(0.02, Vec2(0.3, 0.0)));
  const SmallBlurryImage far = sbi_of(render_warped(0.3, Vec2(4.0, -3.0)));
  EXPECT_DOUBLE_EQ(a.zmssd(a), 0.0);
  EXPECT_GT(a.zmssd(near), 0.0);
  EXPECT_LT(a.zmssd(near), a.zmssd(far));
  EXPECT_DOUBLE_EQ(a.zmssd(far), far.zmssd(a));
}

TEST(SmallBlurryImage, AlignmentRecoversRotationAndTranslation) {
  const SmallBlurryImage target = sbi_of(render_warped(0.0, Vec2::Zero()));
  struct Case {
    double angle;
    Vec2 t;
  };
  for (const Case& c : {Case{0.08, Vec2(1.2, -0.7)}, Case{-0.12, Vec2(-0.5, 1.0)}, Case{0.0, Vec2(2.0, 0.0)}}) {
    const SmallBlurryImage current = sbi_of(render_warped(c.angle, c.t));
    const SbiAlignment a = current.align_to(target, 10);
    EXPECT_NEAR(a.angle, c.angle, 0.01) << "case angle " << c.angle;
    EXPECT_NEAR(a.translation.x(), c.t.x(), 0.15) << "case angle " << c.angle;
    EXPECT_NEAR(a.translation.y(), c.t.y(), 0.15) << "case angle " << c.angle;
    EXPECT_GT(a.pixels, 800);
    RecordProperty("angle_error_rad_" + std::to_string(c.angle), std::to_string(a.angle - c.angle));
    RecordProperty("translation_error_px_" + std::to_string(c.angle), std::to_string((a.translation - c.t).norm()));
    // The aligned score is far below the unaligned one.
    EXPECT_LT(a.score, 0.1 * current.zmssd(target));
  }
  // PTAM's 6 iterations are enough for a small motion.
  const SmallBlurryImage small = sbi_of(render_warped(0.04, Vec2(0.5, 0.3)));
  const SbiAlignment six = small.align_to(target, 6);
  EXPECT_NEAR(six.angle, 0.04, 0.01);
  EXPECT_NEAR((six.translation - Vec2(0.5, 0.3)).norm(), 0.0, 0.15);
}

TEST(SmallBlurryImage, AlignmentOfIdenticalImagesIsIdentity) {
  const SmallBlurryImage s = sbi_of(render_warped(0.0, Vec2::Zero()));
  const SbiAlignment a = s.align_to(s);
  EXPECT_NEAR(a.angle, 0.0, 1e-6);
  EXPECT_NEAR(a.translation.norm(), 0.0, 1e-5);
  EXPECT_NEAR(a.score, 0.0, 1e-6);
  EXPECT_EQ(a.pixels, 38 * 28);
}

TEST(SmallBlurryImage, BrightnessOffsetIsAbsorbed) {
  cv::Mat base;
  render_warped(0.05, Vec2(0.4, 0.2)).convertTo(base, CV_8U, 0.5, 0.0);  // headroom: no saturation
  cv::Mat brighter;
  base.convertTo(brighter, CV_8U, 1.0, 40.0);
  // Zero-mean thumbnails: an offset leaves them unchanged (up to rounding in the half-sampling).
  const SmallBlurryImage a = sbi_of(base);
  EXPECT_LT(a.zmssd(sbi_of(brighter)), 1e-3 * a.zmssd(sbi_of(render_warped(0.0, Vec2::Zero()))));
}

}  // namespace
}  // namespace aeroptam::image
