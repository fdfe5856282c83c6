#include "aeroptam/image/subpixel.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <tuple>

#include <Eigen/Cholesky>

namespace aeroptam::image {

Status SubPixConfig::validate() const {
  if (max_iterations < 1) {
    return make_error("", "subpix.max_iterations", "expected >= 1, got " + std::to_string(max_iterations));
  }
  if (!(convergence_px > 0.0)) return make_error("", "subpix.convergence_px", "expected > 0");
  if (!(max_shift_px > 0.0)) return make_error("", "subpix.max_shift_px", "expected > 0");
  return Status::success();
}

namespace {
constexpr int kInner = kPatchSize - 2;  // 6x6 inner pixels with central-difference gradients
constexpr int kInnerPixels = kInner * kInner;
static_assert(kInnerPixels == std::tuple_size_v<decltype(SubPixTemplate::gx)>);
}  // namespace

std::optional<SubPixResult> refine_subpixel(const Template8& t, const cv::Mat& image, const Vec2& start,
                                            const SubPixConfig& config) {
  const SubPixOutcome o = refine_subpixel_outcome(t, image, start, config);
  if (o.status != SubPixStatus::kConverged) return std::nullopt;
  return o.result;
}

SubPixTemplate prepare_subpixel(const Template8& t) {
  SubPixTemplate p;
  // Template Jacobians (steepest-descent images) and the 3x3 Hessian.
  // H = sum of j j^T with j = (gx, gy, 1), accumulated element by element in pixel order.
  double hxx = 0.0, hxy = 0.0, hxb = 0.0, hyy = 0.0, hyb = 0.0;
  for (int r = 1; r < kPatchSize - 1; ++r) {
    for (int c = 1; c < kPatchSize - 1; ++c) {
      const auto i = static_cast<std::size_t>((r - 1) * kInner + (c - 1));
      p.gx[i] = 0.5F * (static_cast<float>(t.at(c + 1, r)) - static_cast<float>(t.at(c - 1, r)));
      p.gy[i] = 0.5F * (static_cast<float>(t.at(c, r + 1)) - static_cast<float>(t.at(c, r - 1)));
      p.value[i] = t.at(c, r);
      const double jx = p.gx[i], jy = p.gy[i];
      hxx += jx * jx;
      hxy += jx * jy;
      hxb += jx;
      hyy += jy * jy;
      hyb += jy;
    }
  }
  Mat3 h;
  h << hxx, hxy, hxb, hxy, hyy, hyb, hxb, hyb, static_cast<double>(kInnerPixels);
  const Eigen::LDLT<Mat3> ldlt(h);
  // A flat or one-dimensional template cannot be localised in both directions.
  p.flat = ldlt.info() != Eigen::Success || !ldlt.isPositive() || std::abs(ldlt.vectorD().minCoeff()) < 1e-6 * h.trace();
  if (!p.flat) p.h_inv = ldlt.solve(Mat3::Identity());
  return p;
}

SubPixOutcome refine_subpixel_outcome(const Template8& t, const cv::Mat& image, const Vec2& start,
                                      const SubPixConfig& config) {
  return refine_subpixel_outcome(prepare_subpixel(t), image, start, config);
}

SubPixOutcome refine_subpixel_outcome(const SubPixTemplate& t, const cv::Mat& image, const Vec2& start,
                                      const SubPixConfig& config) {
  AEROPTAM_CHECK(image.type() == CV_8UC1, "refine_subpixel needs a CV_8UC1 image");
  {
    const Status s = config.validate();
    AEROPTAM_CHECK(s.ok(), s.ok() ? std::string() : s.error().message);
  }
  SubPixOutcome out;
  out.result.pos = start;
  if (t.flat) {
    out.status = SubPixStatus::kFlat;
    return out;
  }
  const Mat3& h_inv = t.h_inv;
  const auto& gx = t.gx;
  const auto& gy = t.gy;
  const auto& tv = t.value;

  const std::size_t stride = image.step[0];
  const std::uint8_t* data = image.ptr<std::uint8_t>(0);
  SubPixResult res;
  res.pos = start;
  auto fail = [&](SubPixStatus st) {
    out.status = st;
    out.result.iterations = res.iterations;
    return out;
  };
  const double max_shift2 = config.max_shift_px * config.max_shift_px;
  const double conv2 = config.convergence_px * config.convergence_px;
  for (int it = 1; it <= config.max_iterations; ++it) {
    // The inner pixels span offsets -3..+2 from pos; bilinear needs pixels floor(pos-3) ..
    // floor(pos+2)+1, all inside the image.
    const double bx = res.pos.x() - (kPatchCentre - 1);
    const double by = res.pos.y() - (kPatchCentre - 1);
    if (!(bx >= 0.0 && by >= 0.0)) return fail(SubPixStatus::kLeftImage);
    const int x0 = static_cast<int>(bx);
    const int y0 = static_cast<int>(by);
    if (x0 + kInner >= image.cols || y0 + kInner >= image.rows) return fail(SubPixStatus::kLeftImage);
    const float fx = static_cast<float>(bx - x0);
    const float fy = static_cast<float>(by - y0);
    const float w00 = (1.0F - fx) * (1.0F - fy);
    const float w10 = fx * (1.0F - fy);
    const float w01 = (1.0F - fx) * fy;
    const float w11 = fx * fy;
    float a0 = 0.0F;
    float a1 = 0.0F;
    float a2 = 0.0F;
    const auto b = static_cast<float>(res.bias);
    for (int r = 0; r < kInner; ++r) {
      const std::uint8_t* p = data + static_cast<std::size_t>(y0 + r) * stride + x0;
      for (int c = 0; c < kInner; ++c) {
        const float v = w00 * p[c] + w10 * p[c + 1] + w01 * p[c + stride] + w11 * p[c + stride + 1];
        const auto i = static_cast<std::size_t>(r * kInner + c);
        const float e = v - tv[i] - b;
        a0 += e * gx[i];
        a1 += e * gy[i];
        a2 += e;
      }
    }
    const Vec3 upd = h_inv * Vec3(a0, a1, a2);
    res.pos -= upd.head<2>();
    res.bias += upd[2];
    res.iterations = it;
    if ((res.pos - start).squaredNorm() > max_shift2) return fail(SubPixStatus::kDiverged);
    if (upd.head<2>().squaredNorm() < conv2) {
      // The final position must still be a valid place for the patch.
      if (res.pos.x() < kPatchCentre - 1 || res.pos.y() < kPatchCentre - 1 ||
          res.pos.x() + kPatchCentre - 1 > image.cols - 1 || res.pos.y() + kPatchCentre - 1 > image.rows - 1) {
        return fail(SubPixStatus::kLeftImage);
      }
      out.status = SubPixStatus::kConverged;
      out.result = res;
      return out;
    }
  }
  out.status = SubPixStatus::kNotConverged;
  out.result = res;
  return out;
}

}  // namespace aeroptam::image

