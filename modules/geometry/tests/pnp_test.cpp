#include "aeroptam/geometry/pnp.hpp"

#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "synthetic.hpp"

namespace aeroptam {
namespace {

struct PnPScene {
  SE3 T_c_w;
  std::vector<Vec3> p_w;
  std::vector<Vec3> bearings;
  std::vector<bool> outlier;
};

PnPScene make_pnp_scene(const Camera& cam, int n, double noise_px, double outlier_fraction, unsigned seed) {
  std::mt19937 rng(seed);
  PnPScene s;
  s.T_c_w = test::look_at(Vec3(0.7, -0.4, -0.3), Vec3(0.2, 0.1, 3.5));
  std::uniform_real_distribution<double> cube(-1.5, 1.5), unit(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, cam.width() - 1.0), v(0.0, cam.height() - 1.0);
  while (static_cast<int>(s.p_w.size()) < n) {
    const Vec3 p(cube(rng), cube(rng), 3.5 + cube(rng));
    const auto uv = test::observe(cam, s.T_c_w * p, noise_px, rng);
    if (!uv) continue;
    const bool out = unit(rng) < outlier_fraction;
    s.p_w.push_back(p);
    s.bearings.push_back(cam.unproject(out ? Vec2(u(rng), v(rng)) : *uv));
    s.outlier.push_back(out);
  }
  return s;
}

void expect_pose(const PnPResult& r, const PnPScene& s) {
  EXPECT_LT((r.T_c_w.inverse().translation() - s.T_c_w.inverse().translation()).norm(), 0.01);
  EXPECT_LT(test::rotation_error_deg(r.T_c_w.so3(), s.T_c_w.so3()), 0.1);
  int wrong = 0;
  for (size_t i = 0; i < s.p_w.size(); ++i) wrong += r.inliers[i] == s.outlier[i];
  EXPECT_LT(wrong, static_cast<int>(0.03 * s.p_w.size()));  // a few outliers land near the truth
}

TEST(PnP, RecoversKnownPoseWith30PercentOutliers) {
  const Camera cam = test::pinhole_camera();
  const PnPScene s = make_pnp_scene(cam, 300, 0.5, 0.3, 1);
  const auto r = solve_pnp_ransac(s.p_w, s.bearings, cam.fx());
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_pose(*r, s);
  EXPECT_LT(r->rms_px, 1.0);
}

TEST(PnP, WorksThroughADistortedCamera) {
  const Camera cam = test::radtan_camera();
  const PnPScene s = make_pnp_scene(cam, 300, 0.5, 0.3, 2);
  const auto r = solve_pnp_ransac(s.p_w, s.bearings, 0.5 * (cam.fx() + cam.fy()));
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_pose(*r, s);
}

TEST(PnP, RefusesPureOutliersAndBadInput) {
  const Camera cam = test::pinhole_camera();
  PnPScene s = make_pnp_scene(cam, 100, 0.5, 1.0, 3);
  PnPConfig config;
  config.min_inliers = 30;
  const auto r = solve_pnp_ransac(s.p_w, s.bearings, cam.fx(), config);
  EXPECT_FALSE(r.ok());
  const auto sizes = solve_pnp_ransac(s.p_w, {s.bearings[0]}, cam.fx());
  ASSERT_FALSE(sizes.ok());
  EXPECT_NE(sizes.error().message.find("bearings"), std::string::npos);
  const auto few = solve_pnp_ransac({s.p_w[0], s.p_w[1], s.p_w[2]}, {s.bearings[0], s.bearings[1], s.bearings[2]}, 500.0);
  ASSERT_FALSE(few.ok());
  EXPECT_NE(few.error().message.find("too few usable matches"), std::string::npos) << few.error().message;
  config.threshold_px = 0;
  const auto bad = solve_pnp_ransac(s.p_w, s.bearings, cam.fx(), config);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("pnp.threshold_px"), std::string::npos);
}

}  // namespace
}  // namespace aeroptam
