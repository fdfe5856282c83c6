#include "aeroptam/image/subpixel.hpp"

#include <random>

#include <gtest/gtest.h>

#include "synthetic.hpp"

namespace aeroptam::image {
namespace {

// A smooth Gaussian blob (sigma 2.5 px) centred at c, optionally with a sharper second blob that
// makes the pattern asymmetric; 3x3 pixel integration.
cv::Mat blob_image(const Vec2& c, double offset = 0.0, bool second_blob = false) {
  return testing::render(
      64, 64,
      [&](double x, double y) {
        const double dx = x - c.x();
        const double dy = y - c.y();
        double v = 60.0 + offset + 140.0 * std::exp(-(dx * dx + dy * dy) / (2 * 2.5 * 2.5));
        if (second_blob) v += 50.0 * std::exp(-((dx - 2.0) * (dx - 2.0) + (dy + 1.0) * (dy + 1.0)) / (2 * 1.6 * 1.6));
        return v;
      },
      3);
}

TEST(SubPixel, RecoversKnownSubPixelShifts) {
  const Template8 t = make_template_no_warp(blob_image(Vec2(32, 32)), {32, 32}).value();
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  double worst = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const Vec2 shift(u(rng), u(rng));
    const double offset = 15.0 * (trial % 3) - 15.0;
    const cv::Mat target = blob_image(Vec2(32, 32) + shift, offset);
    const std::optional<SubPixResult> r = refine_subpixel(t, target, Vec2(32, 32));
    ASSERT_TRUE(r.has_value()) << "trial " << trial << " shift " << shift.transpose();
    const double err = (r->pos - (Vec2(32, 32) + shift)).norm();
    worst = std::max(worst, err);
    EXPECT_LT(err, 0.05) << "shift " << shift.transpose();
    // The bias also absorbs the slight smoothing of bilinear interpolation (~2 grey levels here).
    EXPECT_NEAR(r->bias, offset, 3.0);
    EXPECT_LE(r->iterations, SubPixConfig{}.max_iterations);
  }
  RecordProperty("worst_error_px", std::to_string(worst));
}

TEST(SubPixel, ConvergesFromAnIntegerStartOneAndAHalfPixelsAway) {
  const Template8 t = make_template_no_warp(blob_image(Vec2(32, 32), 0.0, true), {32, 32}).value();
  const Vec2 truth(33.3, 31.2);
  const std::optional<SubPixResult> r = refine_subpixel(t, blob_image(truth, 0.0, true), Vec2(32, 32));
  ASSERT_TRUE(r.has_value());
  EXPECT_LT((r->pos - truth).norm(), 0.05);
}

TEST(SubPixel, FailsOnFlatTemplatesBordersAndRunaways) {
  const cv::Mat flat(64, 64, CV_8UC1, cv::Scalar(100));
  EXPECT_FALSE(refine_subpixel(make_template_no_warp(flat, {32, 32}).value(), blob_image(Vec2(32, 32)), Vec2(32, 32)));
  const Template8 t = make_template_no_warp(blob_image(Vec2(32, 32)), {32, 32}).value();
  // Too close to the border for the patch.
  EXPECT_FALSE(refine_subpixel(t, blob_image(Vec2(2, 30)), Vec2(2.2, 30)));
  // The blob is 6 px away: the update runs further than max_shift_px (or never converges).
  SubPixConfig cfg;
  cfg.max_shift_px = 2.0;
  EXPECT_FALSE(refine_subpixel(t, blob_image(Vec2(38, 32)), Vec2(32, 32), cfg));
  // One iteration is not enough from 0.4 px away.
  SubPixConfig once;
  once.max_iterations = 1;
  EXPECT_FALSE(refine_subpixel(t, blob_image(Vec2(32.4, 32)), Vec2(32, 32), once));
}

TEST(SubPixel, OutcomeNamesWhyARefinementEnded) {
  const cv::Mat flat(64, 64, CV_8UC1, cv::Scalar(100));
  EXPECT_EQ(refine_subpixel_outcome(make_template_no_warp(flat, {32, 32}).value(), blob_image(Vec2(32, 32)), Vec2(32, 32)).status,
            SubPixStatus::kFlat);
  const Template8 t = make_template_no_warp(blob_image(Vec2(32, 32)), {32, 32}).value();
  EXPECT_EQ(refine_subpixel_outcome(t, blob_image(Vec2(2, 30)), Vec2(2.2, 30)).status, SubPixStatus::kLeftImage);
  SubPixConfig tight;
  tight.max_shift_px = 0.2;
  const auto away = refine_subpixel_outcome(t, blob_image(Vec2(33.0, 32)), Vec2(32, 32), tight);
  EXPECT_EQ(away.status, SubPixStatus::kDiverged);
  EXPECT_EQ(away.result.pos, Vec2(32, 32));  // the start, not where it ran to
  // Not converged: the last iterate is kept and has moved towards the truth.
  SubPixConfig once;
  once.max_iterations = 1;
  const auto partial = refine_subpixel_outcome(t, blob_image(Vec2(32.4, 32)), Vec2(32, 32), once);
  EXPECT_EQ(partial.status, SubPixStatus::kNotConverged);
  EXPECT_GT(partial.result.pos.x(), 32.1);
  EXPECT_LT(partial.result.pos.x(), 32.6);
  // Converged: the same answer as refine_subpixel.
  const auto ok = refine_subpixel_outcome(t, blob_image(Vec2(32.3, 31.8)), Vec2(32, 32));
  ASSERT_EQ(ok.status, SubPixStatus::kConverged);
  const auto plain = refine_subpixel(t, blob_image(Vec2(32.3, 31.8)), Vec2(32, 32));
  ASSERT_TRUE(plain.has_value());
  EXPECT_EQ(ok.result.pos, plain->pos);
  EXPECT_LT((ok.result.pos - Vec2(32.3, 31.8)).norm(), 0.05);
}

TEST(SubPixel, ConfigValidation) {
  SubPixConfig c;
  EXPECT_TRUE(c.validate().ok());
  c.convergence_px = 0.0;
  EXPECT_NE(c.validate().error().message.find("subpix.convergence_px"), std::string::npos);
}

}  // namespace
}  // namespace aeroptam::image
