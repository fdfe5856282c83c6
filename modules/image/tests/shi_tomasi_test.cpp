#include "aeroptam/image/shi_tomasi.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "synthetic.hpp"

namespace aeroptam::image {
namespace {

// Independent reference: structure tensor of the true (halved) central-difference gradient,
// averaged over the box; PTAM's score is twice its smaller eigenvalue.
double reference_score(const cv::Mat& im, int x, int y, int hb) {
  Mat2 s = Mat2::Zero();
  int n = 0;
  for (int r = y - hb; r <= y + hb; ++r) {
    for (int c = x - hb; c <= x + hb; ++c) {
      const Vec2 g(0.5 * (im.at<std::uint8_t>(r, c + 1) - im.at<std::uint8_t>(r, c - 1)),
                   0.5 * (im.at<std::uint8_t>(r + 1, c) - im.at<std::uint8_t>(r - 1, c)));
      s += g * g.transpose();
      ++n;
    }
  }
  s /= n;
  return 2.0 * Eigen::SelfAdjointEigenSolver<Mat2>(s).eigenvalues().minCoeff();
}

TEST(ShiTomasi, FlatAndEdgeScoreZero) {
  const cv::Mat flat(40, 40, CV_8UC1, cv::Scalar(90));
  EXPECT_DOUBLE_EQ(shi_tomasi_score(flat, 20, 20), 0.0);
  const cv::Mat edge = testing::render(40, 40, [](double x, double) { return x < 20 ? 30.0 : 200.0; });
  EXPECT_NEAR(shi_tomasi_score(edge, 20, 20), 0.0, 1e-9);
  const cv::Mat ramp = testing::render(40, 40, [](double x, double y) { return 3 * x + 2 * y; });
  EXPECT_NEAR(shi_tomasi_score(ramp, 20, 20), 0.0, 1e-6);  // gradient field of rank 1
}

TEST(ShiTomasi, CornerScoresHighAndMatchesReference) {
  const cv::Mat corner =
      testing::render(40, 40, [](double x, double y) { return (x >= 20 && y >= 20) ? 200.0 : 40.0; });
  const double s = shi_tomasi_score(corner, 20, 20);
  EXPECT_GT(s, 70.0);  // a mapper candidate by PTAM's threshold
  EXPECT_NEAR(s, reference_score(corner, 20, 20, 3), 1e-9);
  // Transposing the image does not change the score.
  cv::Mat t;
  cv::transpose(corner, t);
  EXPECT_NEAR(shi_tomasi_score(t, 20, 20), s, 1e-9);
  // Random texture: the score equals the independent reference everywhere, for two box sizes.
  const cv::Mat noise = testing::random_image(64, 64, 11);
  for (int y = 4; y < 60; y += 7) {
    for (int x = 4; x < 60; x += 5) {
      ASSERT_NEAR(shi_tomasi_score(noise, x, y), reference_score(noise, x, y, 3), 1e-9);
      ASSERT_NEAR(shi_tomasi_score(noise, x, y, 2), reference_score(noise, x, y, 2), 1e-9);
    }
  }
}

TEST(ShiTomasi, ScalesWithContrastSquared) {
  const cv::Mat a = testing::render(40, 40, [](double x, double y) { return (x >= 20 && y >= 20) ? 140.0 : 100.0; });
  const cv::Mat b = testing::render(40, 40, [](double x, double y) { return (x >= 20 && y >= 20) ? 180.0 : 100.0; });
  EXPECT_NEAR(shi_tomasi_score(b, 20, 20), 4.0 * shi_tomasi_score(a, 20, 20), 1e-9);
}

}  // namespace
}  // namespace aeroptam::image
