#include "aeroptam/image/corner_rotation.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "synthetic.hpp"

namespace aeroptam::image {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A camera turning on the spot in front of a textured wall (the plane z = 1 of the world, seen
// by the camera at the origin): the frame of camera rotation R_c_w, rendered exactly.
cv::Mat view(const Camera& cam, const testing::SmoothTexture& tex, const SO3& R_c_w) {
  return testing::render(cam.width(), cam.height(), [&](double u, double v) {
    const Vec3 d = R_c_w.inverse() * cam.unproject(Vec2(u, v));
    if (d.z() <= 0) return 128.0;
    return tex(400.0 * d.x() / d.z() + 500.0, 400.0 * d.y() / d.z() + 400.0);
  });
}

struct Frame {
  ImagePyramid pyramid;
  FrameCorners corners;
};

Frame prepare(const cv::Mat& grey) {
  Frame f{ImagePyramid::build(grey).value(), {}};
  FastDetector det;
  det.detect(f.pyramid, f.corners);
  return f;
}

class CornerRotationTest : public ::testing::Test {
 protected:
  const Camera cam = Camera::create(640, 360, PinholeParams{320, 320, 319.5, 179.5}).value();
  const testing::SmoothTexture tex{7, 1000, 800, 9000, 1.5, 5.0};
};

TEST_F(CornerRotationTest, RecoversATurnFromAnIdentityGuess) {
  // A 1.5-degree yaw and a 0.4-degree pitch between frames (a drone yawing at 45 deg/s, 30 Hz):
  // the image moves by about 8 px, within the search radius of the identity guess.
  const SO3 R_prev = SO3();
  const SO3 R_cur_prev = SO3::exp(Vec3(0.4 * kDeg, 1.5 * kDeg, 0.0));
  const Frame prev = prepare(view(cam, tex, R_prev));
  const Frame cur = prepare(view(cam, tex, R_cur_prev * R_prev));
  const auto r = rotation_from_corners(cam, prev.pyramid, prev.corners, cur.pyramid, cur.corners, SO3());
  ASSERT_TRUE(r.has_value());
  EXPECT_GE(r->inliers, 100);
  EXPECT_LT((r->R_cur_prev * R_cur_prev.inverse()).log().norm(), 0.02 * kDeg);
}

TEST_F(CornerRotationTest, CorrectsAThumbnailGuessThatOverReadsTheTurn) {
  // The guess turns 40 % too far and adds roll (what the thumbnails read on the simulated turn);
  // the fit comes back to the true rotation.
  const SO3 R_cur_prev = SO3::exp(Vec3(0.0, -2.0 * kDeg, 0.0));
  const SO3 guess = SO3::exp(Vec3(0.0, -2.8 * kDeg, 0.5 * kDeg));
  const Frame prev = prepare(view(cam, tex, SO3()));
  const Frame cur = prepare(view(cam, tex, R_cur_prev));
  const auto r = rotation_from_corners(cam, prev.pyramid, prev.corners, cur.pyramid, cur.corners, guess);
  ASSERT_TRUE(r.has_value());
  EXPECT_LT((r->R_cur_prev * R_cur_prev.inverse()).log().norm(), 0.02 * kDeg);
  EXPECT_GT((guess * R_cur_prev.inverse()).log().norm(), 0.5 * kDeg);
}

TEST_F(CornerRotationTest, GivesNoEstimateWhenTheFramesShareNothing) {
  const Frame prev = prepare(view(cam, tex, SO3()));
  const Frame noise = prepare(testing::random_image(640, 360, 3));
  EXPECT_FALSE(rotation_from_corners(cam, prev.pyramid, prev.corners, noise.pyramid, noise.corners, SO3()).has_value());
}

TEST(CornerRotationConfig, NamesTheBadField) {
  CornerRotationConfig c;
  c.min_inliers = 2;
  const auto s = c.validate();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("corner_rotation.min_inliers"), std::string::npos);
}

}  // namespace
}  // namespace aeroptam::image
