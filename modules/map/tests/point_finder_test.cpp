#include "aeroptam/map/point_finder.hpp"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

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

// The frame's image smoothed (Gaussian, sigma 1) and moved right by `dx` pixels (bilinear), with
// the same one corner.
FrameFeatures smoothed_shifted(const FrameFeatures& f, double dx) {
  cv::Mat smooth, moved;
  cv::GaussianBlur(f.pyramid.level(0), smooth, cv::Size(7, 7), 1.0);
  const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, 0);
  cv::warpAffine(smooth, moved, m, smooth.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  FrameFeatures out;
  image::PyramidConfig pc;
  pc.num_levels = 1;
  EXPECT_TRUE(out.pyramid.assign(moved, pc).ok());
  out.corners = f.corners;
  return out;
}

TEST(FindPoint, AnUnrefinedMatchIsKeptAtItsCornerOrDroppedAsConfigured) {
  // The target is the (smoothed) source moved 0.4 px right: the refinement converges there by default; with
  // one iteration and an unreachable tolerance it does not, and keep_unrefined decides.
  const FrameFeatures texture = textured_frame(3, 60.0);
  const FrameFeatures source = smoothed_shifted(texture, 0.0);
  const FrameFeatures target = smoothed_shifted(texture, 0.4);
  FindConfig config;
  const auto refined = find_point(at_centre(), point_at_centre(), source, target, 5.0, config);
  ASSERT_TRUE(refined.has_value());
  EXPECT_EQ(refined->subpix, image::SubPixStatus::kConverged);
  EXPECT_NEAR(refined->uv.x(), 32.4, 0.1);  // (bilinear resampling of a texture: a few hundredths off)
  EXPECT_NEAR(refined->uv.y(), 32.0, 0.1);
  config.subpix.max_iterations = 1;
  config.subpix.convergence_px = 1e-9;
  config.keep_unrefined = true;
  const auto kept = find_point(at_centre(), point_at_centre(), source, target, 5.0, config);
  ASSERT_TRUE(kept.has_value());
  EXPECT_EQ(kept->subpix, image::SubPixStatus::kNotConverged);
  EXPECT_EQ(kept->uv, Vec2(32, 32));  // the corner, not the unfinished iterate
  config.keep_unrefined = false;
  EXPECT_FALSE(find_point(at_centre(), point_at_centre(), source, target, 5.0, config).has_value());
  // Refinement off: the corner, reported as kFlat.
  config.subpixel = false;
  const auto plain = find_point(at_centre(), point_at_centre(), source, target, 5.0, config);
  ASSERT_TRUE(plain.has_value());
  EXPECT_EQ(plain->subpix, image::SubPixStatus::kFlat);
  EXPECT_EQ(plain->uv, Vec2(32, 32));
}

// A 96x96 random texture (seeded, smoothed a little) with a corner at every third pixel: many
// candidates per search circle.
FrameFeatures dense_frame(unsigned seed) {
  cv::Mat img(96, 96, CV_8UC1);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> u(0, 255);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) img.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(u(rng));
  cv::GaussianBlur(img, img, cv::Size(3, 3), 0.8);
  FrameFeatures f;
  image::PyramidConfig pc;
  pc.num_levels = 1;
  EXPECT_TRUE(f.pyramid.assign(img, pc).ok());
  std::vector<image::Corner> corners;
  for (int y = 0; y < img.rows; ++y)
    for (int x = (y % 3); x < img.cols; x += 3) corners.push_back({x, y});
  f.corners.num_levels = 1;
  f.corners.levels[0].assign(corners, img.rows);
  return f;
}

bool same(const std::optional<FoundPoint>& a, const std::optional<FoundPoint>& b) {
  if (a.has_value() != b.has_value()) return false;
  return !a || (a->uv == b->uv && a->level == b->level && a->score == b->score && a->subpix == b->subpix);
}

TEST(FindPointCache, EverySearchGivesWhatAnUncachedSearchWithTheCachedTemplateGives) {
  // The source patch at (48, 48) is sought in a shifted copy of the source (the match at
  // (50, 47)) from predictions around it, as the tracker does: two poses per frame, frame after
  // frame. With refresh limit 0 every result equals the uncached search; with the limit, equals
  // the uncached search under the warp the kept template was made with.
  const FrameFeatures source = dense_frame(5);
  FrameFeatures target = dense_frame(5);
  cv::Mat shifted = cv::Mat(target.pyramid.level(0).size(), CV_8UC1, cv::Scalar(0));
  source.pyramid.level(0)(cv::Rect(0, 1, 94, 95)).copyTo(shifted(cv::Rect(2, 0, 94, 95)));
  image::PyramidConfig pc;
  pc.num_levels = 1;
  ASSERT_TRUE(target.pyramid.assign(shifted, pc).ok());
  MapPoint p;
  p.id = 0;
  p.source_uv = Vec2(48, 48);
  FindConfig config;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> off(-4.0, 4.0);
  std::uniform_real_distribution<double> warp_noise(-0.03, 0.03);
  for (const double limit : {0.0, 0.07}) {
    PointSearchCache cache;
    Mat2 template_warp = Mat2::Identity();
    int reused = 0;
    int found = 0;
    int second_kept = 0;
    for (std::uint64_t frame = 1; frame <= 60; ++frame) {
      Mat2 warp = Mat2::Identity();
      for (int stage = 0; stage < 2; ++stage) {
        PredictedPoint pred;
        // The second search sometimes far from the first (its best outside the new circle), and
        // with the first search's exact warp half of the time (a kept template at limit 0 too).
        const double spread = stage == 1 && frame % 4 == 0 ? 3.0 : 1.0;
        pred.uv = Vec2(50 + spread * off(rng), 47 + spread * off(rng));
        if (stage == 0 || frame % 2 == 0) {
          warp = Mat2::Identity();
          warp(0, 0) += warp_noise(rng);
          warp(1, 0) += warp_noise(rng);
        }
        pred.warp = warp;
        // Radii in both orders: a small circle after a large one and the reverse.
        const double radius = (stage == 0) == (frame % 3 == 0) ? 10.0 : 4.0;
        const bool had = cache.tmpl.has_value();
        const Mat2 before = had ? cache.tmpl->source_per_template : Mat2::Zero();
        const auto got = find_point(pred, p, source, target, radius, config, cache, frame, limit);
        ASSERT_TRUE(cache.tmpl.has_value());
        const bool kept = had && cache.tmpl->source_per_template == before;
        if (!kept) template_warp = pred.warp;
        reused += kept ? 1 : 0;
        second_kept += kept && stage == 1 ? 1 : 0;
        PredictedPoint as_made = pred;
        as_made.warp = template_warp;
        const auto want = find_point(as_made, p, source, target, radius, config);
        ASSERT_TRUE(same(got, want)) << "limit " << limit << " frame " << frame << " stage " << stage;
        found += got ? 1 : 0;
      }
    }
    if (limit == 0.0) {
      EXPECT_EQ(reused, 30);  // exactly the second searches with the first one's warp
    } else {
      EXPECT_GT(reused, 90);  // PTAM's limit keeps the template for warps 0.03 apart
    }
    EXPECT_GE(second_kept, 30);  // the second searches that reuse the first one's circle
    EXPECT_GT(found, 60);
  }
}

TEST(FindPointCache, TheTemplateIsRemadeWhenTheWarpMovedPastTheLimitOrThePatchChanged) {
  const FrameFeatures source = dense_frame(6);
  const FrameFeatures target = dense_frame(6);
  MapPoint p;
  p.source_uv = Vec2(48, 48);
  FindConfig config;
  PointSearchCache cache;
  PredictedPoint pred;
  pred.uv = Vec2(48, 48);
  pred.warp = Mat2::Identity();
  const auto first = find_point(pred, p, source, target, 5.0, config, cache, 1, 0.07);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->score, 0);
  const Mat2 made = cache.tmpl->source_per_template;
  pred.warp(0, 1) = 0.05;  // within 0.07: kept
  find_point(pred, p, source, target, 5.0, config, cache, 2, 0.07);
  EXPECT_EQ(cache.tmpl->source_per_template, made);
  pred.warp(0, 1) = 0.09;  // a column moved by more than 0.07 since it was made: remade
  find_point(pred, p, source, target, 5.0, config, cache, 3, 0.07);
  EXPECT_NE(cache.tmpl->source_per_template, made);
  const Mat2 remade = cache.tmpl->source_per_template;
  p.source_uv = Vec2(40, 44);  // another patch, same warp: remade from the new patch
  find_point(pred, p, source, target, 5.0, config, cache, 4, 0.07);
  EXPECT_EQ(cache.tmpl->source_per_template, remade);
  const auto from_new_patch = image::make_warped_template_at_level(source.pyramid, 0, Vec2(40, 44), pred.warp, 0);
  ASSERT_TRUE(from_new_patch.has_value());
  EXPECT_EQ(cache.tmpl->patch.pixels, from_new_patch->patch.pixels);
  PointSearchCache fresh;
  const auto want = find_point(pred, p, source, target, 5.0, config, fresh, 4, 0.07);
  EXPECT_TRUE(same(find_point(pred, p, source, target, 5.0, config, cache, 5, 0.07), want));
}

}  // namespace
}  // namespace aeroptam::map
