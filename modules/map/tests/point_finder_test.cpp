#include "aeroptam/map/point_finder.hpp"

#include <random>

#include <gtest/gtest.h>

namespace aeroptam::map {
namespace {

// A 64x64 frame: flat grey 100 with a `contrast`-scaled random texture (seeded) in the middle.
FrameFeatures textured_frame(unsigned seed, double contrast) {
  cv::Mat img(64, 64, CV_8UC1, cv::Scalar(100));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int y = 20; y < 44; ++y)
    for (int x = 20; x < 44; ++x) img.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(100 + contrast * u(rng));
  FrameFeatures f;
  image::PyramidConfig pc;
  pc.num_levels = 1;
  EXPECT_TRUE(f.pyramid.assign(img, pc).ok());
  f.corners.num_levels = 1;
  f.corners.levels[0].assign({image::Corner{32, 32}}, img.rows);  // one candidate position
  return f;
}

PredictedPoint at_centre() {
  PredictedPoint pred;
  pred.uv = Vec2(32, 32);
  pred.warp = Mat2::Identity();
  pred.search_level = 0;
  return pred;
}

MapPoint point_at_centre() {
  MapPoint p;
  p.source_level = 0;
  p.source_uv = Vec2(32, 32);
  return p;
}

TEST(FindPoint, EnergyGateRejectsALowContrastPatchThatOnlyLooksLikeNoise) {
  // Source and target hold different faint textures (+-6 grey levels): PTAM's absolute maximum
  // (500 per pixel) accepts the pair; relative to the template's energy it is no match.
  const FrameFeatures source = textured_frame(1, 6.0);
  const FrameFeatures other = textured_frame(2, 6.0);
  FindConfig ptam;
  ptam.subpixel = false;
  EXPECT_TRUE(find_point(at_centre(), point_at_centre(), source, other, 5.0, ptam).has_value());
  FindConfig gated = ptam;
  gated.max_zmssd_per_energy = 0.7;
  EXPECT_FALSE(find_point(at_centre(), point_at_centre(), source, other, 5.0, gated).has_value());
  // The same faint texture still matches under the gate.
  const FrameFeatures same = textured_frame(1, 6.0);
  const auto hit = find_point(at_centre(), point_at_centre(), source, same, 5.0, gated);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->score, 0);
  EXPECT_NEAR((hit->uv - Vec2(32, 32)).norm(), 0.0, 1e-9);
}

}  // namespace
}  // namespace aeroptam::map
