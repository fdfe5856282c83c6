#include <cmath>

#include <gtest/gtest.h>

#include "aeroptam/image/sbi_rotation.hpp"

namespace aeroptam::image {
namespace {

TEST(RotationFromSe2, IdentityWarpGivesIdentity) {
  const Camera cam = Camera::create(640, 480, PinholeParams{500, 500, 319.5, 239.5}).value();
  const SO3 R = rotation_from_se2(cam, 0.0, Vec2::Zero(), Vec2(19.5, 14.5), 16.0);
  EXPECT_LT(R.log().norm(), 1e-9);
}

TEST(RotationFromSe2, InPlaneRotationBecomesRollAboutOpticalAxis) {
  const Camera cam = Camera::create(640, 480, PinholeParams{500, 500, 319.5, 239.5}).value();
  const SO3 R = rotation_from_se2(cam, 0.1, Vec2::Zero(), Vec2(19.5, 14.5), 16.0);
  const Vec3 w = R.log();
  EXPECT_NEAR(w.z(), 0.1, 1e-6);
  EXPECT_NEAR(w.x(), 0.0, 1e-6);
  EXPECT_NEAR(w.y(), 0.0, 1e-6);
}

TEST(RotationFromSe2, ShiftBecomesPanMatchingTheFocalLength) {
  // A thumbnail shift of 2 px right = 32 level-0 px: the scene moved right in the image, so the
  // camera turned left: points rotate by atan(32 / 500) about -y... check by projecting the axis.
  const Camera cam = Camera::create(640, 480, PinholeParams{500, 500, 319.5, 239.5}).value();
  const SO3 R = rotation_from_se2(cam, 0.0, Vec2(2.0, 0.0), Vec2(19.5, 14.5), 16.0);
  const auto uv = cam.project(R * Vec3(0, 0, 1));
  ASSERT_TRUE(uv.has_value());
  EXPECT_NEAR(uv->x() - 319.5, 32.0, 1.0);
  EXPECT_NEAR(uv->y() - 239.5, 0.0, 0.5);
}

}  // namespace
}  // namespace aeroptam::image
