#include "aeroptam/lee/mops.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "synthetic.hpp"

namespace aeroptam::lee {
namespace {

using test::deg;
using test::rad;

double wrap(double a) {
  while (a > test::kPi) a -= 2 * test::kPi;
  while (a < -test::kPi) a += 2 * test::kPi;
  return a;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? std::numeric_limits<double>::quiet_NaN() : v[v.size() / 2];
}

double sse(const cv::Mat& a, int i, const cv::Mat& b, int j) {
  double e = 0;
  for (int k = 0; k < a.cols; ++k) {
    const double d = a.at<float>(i, k) - b.at<float>(j, k);
    e += d * d;
  }
  return e;
}

TEST(MopsConfig, ValidateNamesTheField) {
  EXPECT_TRUE(MopsConfig{}.validate().ok());
  MopsConfig c;
  c.sigma_p = 0.0;
  ASSERT_FALSE(c.validate().ok());
  EXPECT_NE(c.validate().error().message.find("lee.mops.sigma_p"), std::string::npos);
  c = {};
  c.c_robust = 1.5;
  EXPECT_NE(c.validate().error().message.find("lee.mops.c_robust"), std::string::npos);
  c = {};
  c.descriptor_samples = 6;
  EXPECT_NE(c.validate().error().message.find("descriptor_samples"), std::string::npos);
  MopsMatchConfig m;
  m.outlier_ratio = -1;
  EXPECT_NE(m.validate().error().message.find("lee.mops_match.outlier_ratio"), std::string::npos);
}

TEST(MopsPyramid, DecimatesTheSmoothedLevel) {
  const cv::Mat img = test::mondrian(101, 77, 3);
  const MopsPyramid p = build_mops_pyramid(img, 2.0, 1.0, 3);
  ASSERT_EQ(p.levels.size(), 3u);
  EXPECT_EQ(p.levels[1].cols, 51);
  EXPECT_EQ(p.levels[1].rows, 39);
  cv::Mat smooth;
  cv::GaussianBlur(p.levels[0], smooth, cv::Size(0, 0), 1.0, 1.0, cv::BORDER_REFLECT_101);
  for (int y = 0; y < p.levels[1].rows; y += 7)
    for (int x = 0; x < p.levels[1].cols; x += 5)
      EXPECT_NEAR(p.levels[1].at<float>(y, x), smooth.at<float>(2 * y, 2 * x), 1e-3);
}

TEST(Harris, HarmonicMeanPeaksAtCornersNotEdges) {
  // A bright square: four corners, four edges, flat inside and out.
  cv::Mat img(120, 120, CV_32F, cv::Scalar(40.f));
  cv::rectangle(img, cv::Rect(30, 40, 50, 40), cv::Scalar(200.f), cv::FILLED);
  const cv::Mat f = harris_strength(img, 1.0, 1.5);
  const std::vector<HarrisCorner> maxima = harris_maxima(f, 10.0, 1.0, true);
  const std::vector<Vec2> corners = {{29.5, 39.5}, {79.5, 39.5}, {29.5, 79.5}, {79.5, 79.5}};
  ASSERT_EQ(maxima.size(), 4u);
  for (const HarrisCorner& m : maxima) {
    double best = 1e9;
    for (const Vec2& c : corners) best = std::min(best, (m.uv - c).norm());
    EXPECT_LT(best, 2.0) << m.uv.transpose();
  }
  // f_HM is tiny on a straight edge (one eigenvalue ~0) and zero on flat ground.
  EXPECT_LT(f.at<float>(60, 30), 0.05 * maxima[0].strength);
  EXPECT_NEAR(f.at<float>(10, 10), 0.0, 1e-6);
  // f_HM = det / trace by construction: check one pixel against its eigenvalues.
  cv::Mat sm, ix, iy;
  cv::GaussianBlur(img, sm, cv::Size(0, 0), 1.0, 1.0, cv::BORDER_REFLECT_101);
  cv::Sobel(sm, ix, CV_32F, 1, 0, 1, 0.5, 0.0, cv::BORDER_REFLECT_101);
  cv::Sobel(sm, iy, CV_32F, 0, 1, 1, 0.5, 0.0, cv::BORDER_REFLECT_101);
  cv::Mat a = ix.mul(ix), b = iy.mul(iy), c = ix.mul(iy);
  cv::GaussianBlur(a, a, cv::Size(0, 0), 1.5, 1.5, cv::BORDER_REFLECT_101);
  cv::GaussianBlur(b, b, cv::Size(0, 0), 1.5, 1.5, cv::BORDER_REFLECT_101);
  cv::GaussianBlur(c, c, cv::Size(0, 0), 1.5, 1.5, cv::BORDER_REFLECT_101);
  Mat2 H;
  H << a.at<float>(41, 31), c.at<float>(41, 31), c.at<float>(41, 31), b.at<float>(41, 31);
  const Eigen::Vector2d l = H.selfadjointView<Eigen::Lower>().eigenvalues();
  EXPECT_NEAR(f.at<float>(41, 31), l(0) * l(1) / (l(0) + l(1)), 1e-3 * f.at<float>(41, 31));
}

TEST(Harris, SubpixelFitRecoversAnOffCentreMaximum) {
  // The quadratic fit on a strength map with a smooth peak between pixels.
  for (const Vec2& centre : {Vec2(40.3, 35.8), Vec2(41.7, 36.1), Vec2(40.0, 36.45)}) {
    cv::Mat f(80, 80, CV_32F);
    for (int y = 0; y < 80; ++y)
      for (int x = 0; x < 80; ++x)
        f.at<float>(y, x) = static_cast<float>(100.0 * std::exp(-(Vec2(x, y) - centre).squaredNorm() / 8.0));
    const std::vector<HarrisCorner> m = harris_maxima(f, 10.0, 2.0, true);
    ASSERT_EQ(m.size(), 1u);
    EXPECT_LT((m[0].uv - centre).norm(), 0.08) << m[0].uv.transpose();
    const std::vector<HarrisCorner> coarse = harris_maxima(f, 10.0, 2.0, false);
    ASSERT_EQ(coarse.size(), 1u);
    EXPECT_EQ(coarse[0].uv, centre.array().round().matrix());
  }
}

TEST(Harris, CornerLocationFollowsASubpixelShift) {
  // A blurred bright rectangle (analytic: products of erf edges) at two sub-pixel offsets: the
  // detected corners move by the offset.
  auto render = [](double dx, double dy) {
    cv::Mat img(100, 100, CV_32F);
    auto edge = [](double v, double a, double b) {
      const double s = std::sqrt(2.0) * 0.8;
      return 0.5 * (std::erf((v - a) / s) - std::erf((v - b) / s));
    };
    for (int y = 0; y < 100; ++y)
      for (int x = 0; x < 100; ++x)
        img.at<float>(y, x) = static_cast<float>(40.0 + 160.0 * edge(x, 30.0 + dx, 70.0 + dx) * edge(y, 25.0 + dy, 65.0 + dy));
    return img;
  };
  auto corners = [](const cv::Mat& img) {
    std::vector<HarrisCorner> m = harris_maxima(harris_strength(img, 1.0, 1.5), 10.0, 2.0, true);
    std::sort(m.begin(), m.end(), [](auto& a, auto& b) { return a.uv.y() * 1000 + a.uv.x() < b.uv.y() * 1000 + b.uv.x(); });
    return m;
  };
  const auto a = corners(render(0.0, 0.0));
  const auto b = corners(render(0.3, -0.4));
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), 4u);
  for (size_t k = 0; k < 4; ++k) EXPECT_LT((b[k].uv - a[k].uv - Vec2(0.3, -0.4)).norm(), 0.15) << k;
}

TEST(Anms, RadiusMatchesTheDefinition) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 200), s(1, 100);
  std::vector<Vec2> uv(150);
  std::vector<double> st(150);
  for (size_t i = 0; i < uv.size(); ++i) {
    uv[i] = Vec2(u(rng), u(rng));
    st[i] = s(rng);
  }
  std::vector<double> radius;
  const std::vector<int> all = anms(uv, st, 1000, 0.9, &radius);
  EXPECT_EQ(all.size(), uv.size());
  for (size_t i = 0; i < uv.size(); ++i) {
    double r = std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < uv.size(); ++j)
      if (st[i] < 0.9 * st[j]) r = std::min(r, (uv[i] - uv[j]).norm());
    EXPECT_DOUBLE_EQ(radius[i], r) << i;
  }
  for (size_t k = 1; k < all.size(); ++k) EXPECT_GE(radius[static_cast<size_t>(all[k - 1])], radius[static_cast<size_t>(all[k])]);
}

TEST(Anms, KeepsTheRequestedCountSpreadOut) {
  // Heavy-tailed strengths, as Harris gives (log-uniform over three decades): 1500 points over
  // 640x480 and a clump of 60 of the strongest crowded into a 60x60 corner.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(0, 640), uy(0, 480), corner(0, 60), field(0, 8), clump(7, 9);
  std::vector<Vec2> uv;
  std::vector<double> st;
  for (int i = 0; i < 1500; ++i) {
    uv.emplace_back(ux(rng), uy(rng));
    st.push_back(10 * std::exp(field(rng)));
  }
  for (int i = 0; i < 60; ++i) {
    uv.emplace_back(corner(rng), corner(rng));
    st.push_back(10 * std::exp(clump(rng)));
  }
  auto in_corner = [&](const std::vector<int>& idx) {
    int n = 0;
    for (int i : idx) n += uv[static_cast<size_t>(i)].x() < 60 && uv[static_cast<size_t>(i)].y() < 60;
    return n;
  };
  // Keeping the strongest hundred would take most of the clump.
  std::vector<int> strongest(uv.size());
  std::iota(strongest.begin(), strongest.end(), 0);
  std::sort(strongest.begin(), strongest.end(), [&](int a, int b) { return st[static_cast<size_t>(a)] > st[static_cast<size_t>(b)]; });
  strongest.resize(100);
  EXPECT_GE(in_corner(strongest), 40);
  const int want = 100;
  std::vector<double> radius;
  const std::vector<int> kept = anms(uv, st, want, 0.9, &radius);
  ASSERT_EQ(kept.size(), static_cast<size_t>(want));
  std::vector<int> sorted = kept;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::unique(sorted.begin(), sorted.end()), sorted.end());
  // ANMS keeps a few (those within c_robust of the clump's best are never suppressed by it).
  EXPECT_LE(in_corner(kept), 6);
  // Spread: every cell of a 4x4 grid holds a point; the smallest kept radius is large (100
  // evenly spread points on 640x480 are ~55 px apart); and no kept point lies within that radius
  // of a kept point that could suppress it (the ANMS guarantee).
  int cells[4][4] = {};
  double r_min = 1e9;
  for (int i : kept) r_min = std::min(r_min, radius[static_cast<size_t>(i)]);
  EXPECT_GT(r_min, 20.0);
  for (size_t a = 0; a < kept.size(); ++a) {
    const size_t i = static_cast<size_t>(kept[a]);
    cells[std::min(3, static_cast<int>(uv[i].y() / 120))][std::min(3, static_cast<int>(uv[i].x() / 160))]++;
    for (size_t b = 0; b < kept.size(); ++b) {
      const size_t j = static_cast<size_t>(kept[b]);
      if (st[i] < 0.9 * st[j]) {
        EXPECT_GE((uv[i] - uv[j]).norm(), r_min);
      }
    }
  }
  for (auto& row : cells)
    for (int n : row) EXPECT_GT(n, 0);
  // Fewer points than asked: all of them.
  EXPECT_EQ(anms(std::span(uv).first(10), std::span(st).first(10), 50, 0.9).size(), 10u);
}

TEST(Haar, CoefficientsOfKnownPatches) {
  float p[64];
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) p[y * 8 + x] = x < 4 ? 1.f : -1.f;
  auto c = haar_coefficients(p);
  EXPECT_FLOAT_EQ(c[0], 2.f);
  EXPECT_FLOAT_EQ(c[1], 0.f);
  EXPECT_FLOAT_EQ(c[2], 0.f);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) p[y * 8 + x] = (x < 4) == (y < 4) ? 1.f : -1.f;
  c = haar_coefficients(p);
  EXPECT_FLOAT_EQ(c[0], 0.f);
  EXPECT_FLOAT_EQ(c[1], 0.f);
  EXPECT_FLOAT_EQ(c[2], 2.f);
}

class MopsImage : public ::testing::Test {
 protected:
  void SetUp() override { image_ = test::mondrian(640, 480, 42, 500, 1.2); }
  cv::Mat image_;
  Mops mops_{};
};

TEST_F(MopsImage, DetectsTheRequestedCountWithNormalisedDescriptors) {
  const MopsDetection d = mops_.detect(test::to_u8(image_));
  EXPECT_EQ(d.features.size(), 500u);
  ASSERT_GE(d.candidates_per_level.size(), 2u);
  int level0 = 0;
  for (const MopsFeature& f : d.features) {
    level0 += f.level == 0;
    const double s = std::pow(2.0, f.level);
    EXPECT_NEAR((f.uv - f.uv_level * s).norm(), 0.0, 1e-9);
    // Inside the descriptor border of its level.
    EXPECT_GE(f.uv_level.x(), mops_.descriptor_border() - 1e-9);
    EXPECT_GE(f.uv_level.y(), mops_.descriptor_border() - 1e-9);
    EXPECT_GT(f.strength, 10.0);
  }
  // The budget follows level area: most points on level 0, some on the next.
  EXPECT_GT(level0, 300);
  EXPECT_LT(level0, 500);
  const MopsFeatures m = mops_.describe(d);
  ASSERT_EQ(m.descriptors.rows, static_cast<int>(m.features.size()));
  EXPECT_GE(m.features.size(), 490u);
  for (int i = 0; i < m.descriptors.rows; ++i) {
    const cv::Mat row = m.descriptors.row(i);
    cv::Scalar mean, sd;
    cv::meanStdDev(row, mean, sd);
    EXPECT_NEAR(mean[0], 0.0, 1e-4);
    EXPECT_NEAR(sd[0], 1.0, 1e-4);
  }
}

TEST_F(MopsImage, BrightnessChangeLeavesFeaturesAndDescriptorsUnchanged) {
  // Gain and bias on a float image: Harris scales by gain^2, ANMS depends on strength ratios
  // only, positions and orientations are unchanged and the normalised descriptors equal.
  // The threshold is the one absolute quantity: scaled with gain^2, the candidates are the same.
  const cv::Mat bright = image_ * 0.7 + 40.0;
  MopsConfig c;
  c.threshold *= 0.49;
  const MopsFeatures a = mops_.describe(mops_.detect(image_));
  const MopsFeatures b = Mops(c).describe(Mops(c).detect(bright));
  size_t found = 0;
  for (size_t i = 0; i < a.features.size(); ++i) {
    for (size_t j = 0; j < b.features.size(); ++j) {
      if (b.features[j].level != a.features[i].level || (a.features[i].uv - b.features[j].uv).norm() > 1e-3) continue;
      ++found;
      EXPECT_NEAR(wrap(a.features[i].orientation - b.features[j].orientation), 0.0, 1e-4);
      EXPECT_NEAR(b.features[j].strength, 0.49 * a.features[i].strength, 1e-3 * a.features[i].strength);
      EXPECT_LT(sse(a.descriptors, static_cast<int>(i), b.descriptors, static_cast<int>(j)), 1e-4);
      break;
    }
  }
  EXPECT_GT(found, 0.98 * a.features.size());
}

TEST_F(MopsImage, RotationAndBrightnessInvariantDescriptors) {
  // Rotate by 35 degrees about the centre and change gain and bias (8-bit, as a camera gives).
  const double alpha = rad(35.0);
  const cv::Point2f centre(319.5f, 239.5f);
  const cv::Mat A = cv::getRotationMatrix2D(centre, -deg(alpha), 1.0);  // OpenCV: positive = anticlockwise on screen
  cv::Mat rotated;
  cv::warpAffine(image_, rotated, A, image_.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT_101);
  const cv::Mat changed = rotated * 0.8 + 25.0;
  auto map = [&](const Vec2& p) {
    return Vec2(A.at<double>(0, 0) * p.x() + A.at<double>(0, 1) * p.y() + A.at<double>(0, 2),
                A.at<double>(1, 0) * p.x() + A.at<double>(1, 1) * p.y() + A.at<double>(1, 2));
  };
  const MopsDetection d0 = mops_.detect(test::to_u8(image_));
  const MopsDetection d1 = mops_.detect(test::to_u8(changed));
  const MopsFeatures m0 = mops_.describe(d0);
  const MopsFeatures m1 = mops_.describe(d1);

  // (1) The descriptor itself: sampled at the mapped position with the rotated orientation it
  // equals the original (up to interpolation and 8-bit rounding); other features are far away.
  std::vector<double> same, other;
  std::vector<float> buf(64);
  for (size_t i = 0; i < m0.features.size(); ++i) {
    const MopsFeature& f = m0.features[i];
    if ((f.uv - Vec2(319.5, 239.5)).norm() > 150) continue;  // stays well inside the rotated view
    const double s = std::pow(2.0, f.level);
    if (!mops_.describe_at(d1.pyramid, f.level, map(f.uv) / s, f.orientation + alpha, buf.data())) continue;
    const cv::Mat row(1, 64, CV_32F, buf.data());
    same.push_back(sse(m0.descriptors, static_cast<int>(i), row, 0));
    other.push_back(sse(m0.descriptors, static_cast<int>(i), m0.descriptors, static_cast<int>((i + 7) % m0.features.size())));
  }
  ASSERT_GT(same.size(), 60u);
  EXPECT_LT(median(same), 3.0);   // of 128 for unrelated unit-variance patches
  EXPECT_GT(median(other), 60.0);

  // (2) Through the detector: repeated features have the rotated orientation and a close
  // descriptor.
  std::vector<double> dtheta, dsse;
  for (size_t i = 0; i < m0.features.size(); ++i) {
    const MopsFeature& f = m0.features[i];
    if ((f.uv - Vec2(319.5, 239.5)).norm() > 150) continue;
    const Vec2 p = map(f.uv);
    for (size_t j = 0; j < m1.features.size(); ++j) {
      const MopsFeature& g = m1.features[j];
      if (g.level != f.level || (g.uv - p).norm() > 1.5 * std::pow(2.0, f.level)) continue;
      dtheta.push_back(std::abs(wrap(g.orientation - f.orientation - alpha)));
      dsse.push_back(sse(m0.descriptors, static_cast<int>(i), m1.descriptors, static_cast<int>(j)));
      break;
    }
  }
  ASSERT_GT(dtheta.size(), 40u);
  EXPECT_LT(deg(median(dtheta)), 3.0);
  EXPECT_LT(median(dsse), 8.0);
}

TEST_F(MopsImage, MatchingARotatedBrightenedImageIsMostlyCorrect) {
  const double alpha_deg = 25.0;
  const cv::Mat A = cv::getRotationMatrix2D(cv::Point2f(319.5f, 239.5f), alpha_deg, 1.0);
  cv::Mat rotated;
  cv::warpAffine(image_, rotated, A, image_.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT_101);
  const cv::Mat changed = rotated * 1.1 - 5.0;
  const MopsFeatures m0 = mops_.describe(mops_.detect(test::to_u8(image_)));
  const MopsFeatures m1 = mops_.describe(mops_.detect(test::to_u8(changed)));
  auto correct = [&](const std::vector<cv::DMatch>& matches) {
    int ok = 0;
    for (const cv::DMatch& m : matches) {
      const Vec2 p = m0.features[static_cast<size_t>(m.queryIdx)].uv;
      const Vec2 q(A.at<double>(0, 0) * p.x() + A.at<double>(0, 1) * p.y() + A.at<double>(0, 2),
                   A.at<double>(1, 0) * p.x() + A.at<double>(1, 1) * p.y() + A.at<double>(1, 2));
      ok += (m1.features[static_cast<size_t>(m.trainIdx)].uv - q).norm() < 4.0;
    }
    return ok;
  };
  const std::vector<cv::DMatch> bf = match_mops(m0, m1);
  ASSERT_GT(bf.size(), 60u);
  EXPECT_GT(correct(bf), 0.85 * bf.size());
  for (size_t k = 1; k < bf.size(); ++k) EXPECT_LT(bf[k - 1].queryIdx, bf[k].queryIdx);
  // The outlier distance constraint removes matches: a looser ratio keeps more, mostly wrong ones.
  MopsMatchConfig loose;
  loose.outlier_ratio = 1.5;
  const std::vector<cv::DMatch> all = match_mops(m0, m1, loose);
  EXPECT_GT(all.size(), bf.size());
  EXPECT_LT(correct(all), 0.85 * all.size());
  // The Haar index keeps most correct matches.
  MopsMatchConfig haar;
  haar.haar_index = true;
  const std::vector<cv::DMatch> hm = match_mops(m0, m1, haar);
  EXPECT_GT(correct(hm), 0.6 * correct(bf));
  EXPECT_GT(correct(hm), 0.85 * hm.size());
}

TEST_F(MopsImage, DeterministicRunToRun) {
  const cv::Mat u8 = test::to_u8(image_);
  const MopsFeatures a = mops_.describe(mops_.detect(u8));
  const MopsFeatures b = mops_.describe(mops_.detect(u8));
  ASSERT_EQ(a.features.size(), b.features.size());
  EXPECT_EQ(cv::norm(a.descriptors, b.descriptors, cv::NORM_INF), 0.0);
  for (size_t i = 0; i < a.features.size(); ++i) EXPECT_EQ(a.features[i].uv, b.features[i].uv);
}

}  // namespace
}  // namespace aeroptam::lee
