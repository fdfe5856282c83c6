#include "aeroptam/fast/orb_grid.hpp"

#include <algorithm>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "synthetic_contrast.hpp"
#include "test_support.hpp"

namespace aeroptam::fast {
namespace {

using image::Corner;

std::vector<Corner> in_rect(const image::LevelCorners& lc, const cv::Rect& r) {
  std::vector<Corner> out;
  for (const Corner& c : lc.rows(r.y, r.y + r.height - 1)) {
    if (r.contains(cv::Point(c.x, c.y))) out.push_back(c);
  }
  return out;
}

TEST(OrbGridConfig, DefaultsAreOrbSlamsAndValidateNamesTheField) {
  OrbGridConfig c;
  EXPECT_TRUE(c.validate().ok());
  EXPECT_EQ(c.cell_size, 30);
  EXPECT_EQ(c.ini_th_fast, 20);
  EXPECT_EQ(c.min_th_fast, 7);
  c.cell_size = 0;
  EXPECT_EQ(c.validate().error().message.rfind("fast.orb_grid.cell_size:", 0), 0u);
  c = {};
  c.min_th_fast = 21;
  EXPECT_EQ(c.validate().error().message.rfind("fast.orb_grid.ini_th_fast:", 0), 0u);
  c = {};
  c.min_th_fast = -1;
  EXPECT_EQ(c.validate().error().message.rfind("fast.orb_grid.min_th_fast:", 0), 0u);
}

TEST(OrbGridDetector, CellsPartitionTheDetectableArea) {
  const OrbGridDetector det;
  for (const cv::Size size : {cv::Size(640, 480), cv::Size(80, 60), cv::Size(37, 23), cv::Size(7, 7)}) {
    const std::vector<cv::Rect> cells = det.cells(size);
    cv::Mat cover(size, CV_8UC1, cv::Scalar(0));
    for (const cv::Rect& r : cells) {
      ASSERT_LT(r.width, 2 * 30);  // floor(W / 30) cells of ceil(W / n) pixels
      ASSERT_LT(r.height, 2 * 30);
      cover(r) += 1;
    }
    const cv::Rect area(3, 3, size.width - 6, size.height - 6);
    EXPECT_EQ(cv::countNonZero(cover), area.area()) << size;
    EXPECT_EQ(cv::countNonZero(cover(area) == 1), area.area()) << size;  // each pixel exactly once
  }
  EXPECT_EQ(det.cells(cv::Size(640, 480)).size(), 21u * 15u);  // 634 / 30 = 21 columns, 474 / 30 = 15 rows
  EXPECT_EQ(det.cells(cv::Size(640, 480))[0], cv::Rect(3, 3, 31, 32));  // ceil(634 / 21), ceil(474 / 15)
  EXPECT_TRUE(det.cells(cv::Size(6, 6)).empty());
}

// Left third strongly textured, middle third dim texture (no corner at 20, many at 7), right
// third flat.
cv::Mat three_regions() {
  const testing::RandomChecker texture(3, 640, 480);
  cv::Mat out(480, 640, CV_8UC1, cv::Scalar(128));
  texture.render(128.0, 100.0).colRange(0, 213).copyTo(out.colRange(0, 213));
  texture.render(128.0, 20.0).colRange(213, 426).copyTo(out.colRange(213, 426));
  return out;
}

TEST(OrbGridDetector, TexturedCellsKeepThresholdTwentyEmptyCellsRetryAtSeven) {
  const image::ImagePyramid pyr = testing::pyramid_of(three_regions());
  OrbGridDetector det;
  image::FrameCorners out;
  const image::LevelCounts counts = det.detect(pyr, out);
  EXPECT_EQ(out.num_levels, 4);
  EXPECT_EQ(out.thresholds, (image::LevelThresholds{20, 20, 20, 20}));
  EXPECT_EQ(out.rounds, 2);
  image::FastDetector reference;
  for (int l = 0; l < 4; ++l) {
    const auto i = static_cast<std::size_t>(l);
    const cv::Mat& im = pyr.level(l);
    image::LevelCorners at20, at7;
    reference.detect_level(im, 20, at20);
    reference.detect_level(im, 7, at7);
    int textured = 0, retried_found = 0, empty = 0, textured_with_more_at_7 = 0, total = 0;
    for (const cv::Rect& cell : det.cells(im.size())) {
      const std::vector<Corner> got = in_rect(out.levels[i], cell);
      const std::vector<Corner> r20 = in_rect(at20, cell);
      const std::vector<Corner> r7 = in_rect(at7, cell);
      total += static_cast<int>(got.size());
      if (!r20.empty()) {
        EXPECT_EQ(got, r20) << "level " << l << " cell " << cell;  // textured: threshold 20 only
        ++textured;
        textured_with_more_at_7 += r7.size() > r20.size();
      } else {
        EXPECT_EQ(got, r7) << "level " << l << " cell " << cell;  // retried at 7
        r7.empty() ? ++empty : ++retried_found;
      }
    }
    EXPECT_EQ(total, counts.corners[i]);  // nothing outside the cells
    EXPECT_EQ(static_cast<int>(out.levels[i].size()), counts.corners[i]);
    const OrbGridLevelStats& st = det.last_stats().levels[i];
    EXPECT_EQ(st.cells, static_cast<int>(det.cells(im.size()).size()));
    EXPECT_EQ(st.retried, retried_found + empty);
    EXPECT_EQ(st.empty, empty);
    std::printf("orb-grid level %d: %d cells, %d at 20, %d retried at 7 with corners, %d empty; %d corners\n", l,
                st.cells, textured, retried_found, empty, counts.corners[i]);
    if (l <= 1) {  // the layout guarantees all three kinds on the fine levels
      EXPECT_GT(textured, 0);
      EXPECT_GT(textured_with_more_at_7, 0);  // so "kept at 20" is a real distinction
      EXPECT_GT(retried_found, 0);
      EXPECT_GT(empty, 0);
    }
  }
}

TEST(OrbGridDetector, NonMaxSuppressionKeepsASubset) {
  const image::ImagePyramid pyr = testing::pyramid_of(three_regions());
  OrbGridConfig c;
  c.nonmax_suppression = true;
  OrbGridDetector nms(c);
  OrbGridDetector all;
  image::FrameCorners a, b;
  nms.detect(pyr, a);
  all.detect(pyr, b);
  for (int l = 0; l < 4; ++l) {
    const auto i = static_cast<std::size_t>(l);
    EXPECT_LT(a.levels[i].size(), b.levels[i].size());
    for (const Corner& k : a.levels[i].corners()) {
      EXPECT_TRUE(std::binary_search(b.levels[i].corners().begin(), b.levels[i].corners().end(), k,
                                     [](const Corner& p, const Corner& q) { return p.y < q.y || (p.y == q.y && p.x < q.x); }));
    }
  }
}

TEST(OrbGridDetector, FewerLevelsLeaveTheRestEmpty) {
  image::PyramidConfig pc;
  pc.num_levels = 2;
  auto pyr = image::ImagePyramid::build(three_regions(), pc);
  ASSERT_TRUE(pyr.ok());
  OrbGridDetector det;
  image::FrameCorners out;
  const image::LevelCounts counts = det.detect(*pyr, out);
  EXPECT_EQ(out.num_levels, 2);
  EXPECT_GT(counts.corners[1], 0);
  EXPECT_EQ(counts.corners[2], 0);
  EXPECT_TRUE(out.levels[3].empty());
  EXPECT_EQ(out.thresholds[2], 0);
  EXPECT_EQ(det.last_stats().levels[2].cells, 0);
}

}  // namespace
}  // namespace aeroptam::fast
