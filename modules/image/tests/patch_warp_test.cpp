#include "aeroptam/image/patch_warp.hpp"

#include <cmath>

#include <Eigen/LU>
#include <gtest/gtest.h>

#include "synthetic.hpp"

namespace aeroptam::image {
namespace {

Mat2 rotation(double a) {
  Mat2 r;
  r << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return r;
}

TEST(PatchWarp, SearchLevelFromDeterminant) {
  auto level = [](double det, int source_level = 0, int levels = 4) {
    const Mat2 a = std::sqrt(det) * rotation(0.3);
    return choose_search_level(a, source_level, levels);
  };
  EXPECT_EQ(level(1.0), 0);
  EXPECT_EQ(level(0.3), 0);
  EXPECT_EQ(level(2.9), 0);
  EXPECT_EQ(level(3.1), 1);   // 3.1 / 4 = 0.78
  EXPECT_EQ(level(4.0), 1);
  EXPECT_EQ(level(13.0), 2);  // 13 / 16 = 0.81
  EXPECT_EQ(level(50.0), 3);  // 50 / 64 = 0.78
  EXPECT_EQ(level(190.0), 3);  // 190 / 64 = 2.97
  EXPECT_FALSE(level(200.0).has_value());  // 3.1 at the top level: too close
  EXPECT_FALSE(level(0.2).has_value());    // too far
  EXPECT_EQ(level(13.0, 0, 2), std::nullopt);  // 13 / 4 > 3 with only two levels
  // A patch from source level 1 covers 4x the level-0 area.
  EXPECT_EQ(level(1.0, 1), 1);
  EXPECT_EQ(level(0.25, 1), 0);
  EXPECT_EQ(level(0.06, 2), 0);  // 0.06 * 16 = 0.96
  // Reflection (negative determinant) and degenerate warps are rejected.
  Mat2 flip;
  flip << -1, 0, 0, 1;
  EXPECT_FALSE(choose_search_level(flip).has_value());
  EXPECT_FALSE(choose_search_level(Mat2::Zero()).has_value());
}

// Renders the source image f and a target image seen through the warp A about the point:
// target(y) = f(A^-1 (y - q0) + p0), so d(target)/d(source) = A and p0 (source level 0) maps to
// q0 (target level 0).
// Both images integrate over the pixel area (3x3 supersampling), like a camera.
struct WarpScene {
  testing::SmoothTexture f{21, 320, 240, 1250, 2.0, 4.0, 90.0};
  cv::Mat source;
  cv::Mat target;
  WarpScene(const Mat2& a, const Vec2& p0, const Vec2& q0) {
    source = testing::render(320, 240, [this](double x, double y) { return f(x, y); }, 3);
    const Mat2 ai = a.inverse();
    target = testing::render(
        320, 240,
        [&](double x, double y) {
          const Vec2 s = ai * (Vec2(x, y) - q0) + p0;
          return f(s.x(), s.y());
        },
        3);
  }
};

struct PatchDiff {
  double mean_abs = 0;
  int max_abs = 0;
};

PatchDiff compare(const Template8& a, const Template8& b) {
  PatchDiff d;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    const int e = std::abs(static_cast<int>(a.pixels[i]) - static_cast<int>(b.pixels[i]));
    d.mean_abs += e / 64.0;
    d.max_abs = std::max(d.max_abs, e);
  }
  return d;
}

TEST(PatchWarp, TemplateMatchesTargetForScale2Rotation30) {
  const Mat2 a = 2.0 * rotation(30.0 * M_PI / 180.0);
  const Vec2 p0(150, 125);
  const Vec2 q1(85, 55);                     // integer position on target level 1
  const Vec2 q0 = level_to_zero(q1, 1);      // (170.5, 110.5)
  const WarpScene scene(a, p0, q0);
  const ImagePyramid src = ImagePyramid::build(scene.source).value();
  const ImagePyramid tgt = ImagePyramid::build(scene.target).value();

  const std::optional<WarpedTemplate> w = make_warped_template(src, 0, p0, a);
  ASSERT_TRUE(w.has_value());
  EXPECT_EQ(w->search_level, 1);  // det 4 -> level 1
  EXPECT_NEAR((w->source_per_template - 2.0 * a.inverse()).norm(), 0.0, 1e-12);
  const Template8 truth = make_template_no_warp(tgt.level(1), {85, 55}).value();
  const PatchDiff d = compare(w->patch, truth);
  EXPECT_LT(d.mean_abs, 1.5);
  EXPECT_LE(d.max_abs, 4);
  // The template is informative (not flat), so the comparison means something ...
  EXPECT_GT(w->patch.sum_sq - w->patch.sum * w->patch.sum / 64, 64 * 64) << "template std below 8 grey levels";
  // ... and an unwarped template from the source does NOT match the target.
  const Template8 naive = make_template_no_warp(src.level(1), {75, 62}).value();  // ~p0 at level 1
  EXPECT_GT(compare(naive, truth).mean_abs, 3.0 * d.mean_abs);
  // The ZMSSD of the warped template at the true position is far below PTAM's threshold.
  EXPECT_LT(zmssd_at(w->patch, tgt.level(1), 85, 55), kDefaultMaxZmssd / 10);
}

TEST(PatchWarp, TemplateFromAHigherSourceLevel) {
  // The target sees the scene half as large and rotated by -20 deg; the source patch lives on
  // source level 1, so the effective determinant is 0.25 * 4 = 1 -> target level 0.
  const Mat2 a = 0.5 * rotation(-20.0 * M_PI / 180.0);
  const Vec2 p1(75, 60);
  const Vec2 p0 = level_to_zero(p1, 1);
  const Vec2 q0(165, 100);
  const WarpScene scene(a, p0, q0);
  const ImagePyramid src = ImagePyramid::build(scene.source).value();
  const ImagePyramid tgt = ImagePyramid::build(scene.target).value();
  const std::optional<WarpedTemplate> w = make_warped_template(src, 1, p1, a);
  ASSERT_TRUE(w.has_value());
  EXPECT_EQ(w->search_level, 0);
  const Template8 truth = make_template_no_warp(tgt.level(0), {165, 100}).value();
  const PatchDiff d = compare(w->patch, truth);
  // Resampling differences (source box filter + bilinear vs the target's pixel integration) on
  // this high-contrast texture (template std ~23 grey levels) stay small on average.
  EXPECT_LT(d.mean_abs, 2.0);
  EXPECT_LE(d.max_abs, 10);
  // The rotation direction matters: the mirrored rotation gives a much worse template.
  const std::optional<WarpedTemplate> wrong = make_warped_template(src, 1, p1, a.transpose());
  ASSERT_TRUE(wrong.has_value());
  EXPECT_GT(compare(wrong->patch, truth).mean_abs, 3.0 * d.mean_abs);
}

TEST(PatchWarp, RejectsWarpsThatLeaveTheSourceOrDegenerate) {
  const cv::Mat im = testing::random_image(640, 480, 3);
  const ImagePyramid src = ImagePyramid::build(im).value();
  // Near the border a rotated template samples outside the image.
  EXPECT_FALSE(make_warped_template(src, 0, Vec2(4, 100), rotation(0.5)).has_value());
  EXPECT_TRUE(make_warped_template(src, 0, Vec2(20, 100), rotation(0.5)).has_value());
  EXPECT_FALSE(make_warped_template(src, 0, Vec2(300, 200), 20.0 * Mat2::Identity()).has_value());
  EXPECT_FALSE(make_warped_template(src, 0, Vec2(300, 200), 0.4 * Mat2::Identity()).has_value());
  EXPECT_FALSE(make_warped_template_at_level(src, 0, Vec2(300, 200), Mat2::Zero(), 0).has_value());
  // Identity warp on level 0 reproduces the unwarped template exactly.
  const std::optional<WarpedTemplate> id = make_warped_template(src, 0, Vec2(300, 200), Mat2::Identity());
  ASSERT_TRUE(id.has_value());
  EXPECT_EQ(id->patch.pixels, make_template_no_warp(im, {300, 200})->pixels);
  EXPECT_EQ(id->patch.sum, make_template_no_warp(im, {300, 200})->sum);
}

}  // namespace
}  // namespace aeroptam::image
